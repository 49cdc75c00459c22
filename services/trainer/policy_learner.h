#pragma once
// What the trainer learns, without DDS: every record's searches into the likelihood counts, its
// judged steps and sibling pairs into the step-success model's evidence, and the policy
// (LikelihoodModel) as of all records learned so far. The node publishes it; a bench or a test
// can run it on records alone.
#include <cstddef>

#include "experience.h"
#include "mnemo/records/episode.pb.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"
#include "planning/step_model.h"

namespace mnemo::trainer {

class PolicyLearner {
 public:
  explicit PolicyLearner(const planning::LearnedLikelihood::Options& likelihood = {}) : likelihood_(likelihood) {}

  /// What one record added.
  struct Learned {
    ExperienceCounts counts;
    size_t step_examples = 0, step_pairs = 0;
  };
  Learned Learn(const records::EpisodeRecord& record);

  /// The policy as of every record learned: the likelihood counts, and the step-success model
  /// refitted from all evidence (a few thousand steps: well under a second), so that a version
  /// never depends on the order the records came in. No step model when there is no evidence.
  records::LikelihoodModel Policy(const planning::StepSuccessModel::FitOptions& fit_options,
                                  planning::StepSuccessModel::FitReport* fit = nullptr) const;

  size_t likelihood_counts() const { return likelihood_.size(); }
  size_t step_examples() const { return steps_.examples.size(); }
  size_t step_pairs() const { return steps_.pairs.size(); }

 private:
  planning::LearnedLikelihood likelihood_;
  StepEvidence steps_;
};

}  // namespace mnemo::trainer
