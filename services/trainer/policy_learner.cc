#include "policy_learner.h"

namespace mnemo::trainer {

PolicyLearner::Learned PolicyLearner::Learn(const records::EpisodeRecord& r) {
  Learned out;
  out.counts = LearnFromRecord(r, &likelihood_);
  auto evidence = StepEvidenceFromRecord(r);
  out.step_examples = evidence.examples.size();
  out.step_pairs = evidence.pairs.size();
  steps_.examples.insert(steps_.examples.end(), evidence.examples.begin(), evidence.examples.end());
  steps_.pairs.insert(steps_.pairs.end(), evidence.pairs.begin(), evidence.pairs.end());
  return out;
}

records::LikelihoodModel PolicyLearner::Policy(const planning::StepSuccessModel::FitOptions& fit_options,
                                               planning::StepSuccessModel::FitReport* fit) const {
  records::LikelihoodModel proto;
  likelihood_.ToProto(&proto);
  planning::StepSuccessModel::FitReport report;
  const auto step_model = planning::StepSuccessModel::Fit(steps_.examples, steps_.pairs, fit_options, &report);
  if (!step_model.empty()) step_model.ToProto(proto.mutable_step_success());
  if (fit) *fit = report;
  return proto;
}

}  // namespace mnemo::trainer
