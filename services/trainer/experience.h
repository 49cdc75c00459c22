#pragma once
// Likelihoods P_S learned from the robot's own experience: what its searches and views revealed,
// as the feedback collector recorded it (the memory after each step), never the simulator's
// truth. A step that navigated to a piece of furniture and got there is a search of it: every
// object category the memory then believed on or in it counts as found there, and every other
// object type known to the episode (the task's goal types and every type its memory ever held)
// counts as not found there. A one-goal "all the X" task adds how many X its home held (the
// stopping model), from the judge's percent complete and what the memory believed delivered. A
// search of furniture stood at before, from its other side, tells the perception model how much
// the earlier looks there missed (planning::MissModel). Picks of entities and visits to the
// furniture they were held at tell it what the memory's labels turn out to be (planning::LabelModel).
#include "mnemo/records/episode.pb.h"
#include "planning/likelihood.h"
#include "planning/step_model.h"

namespace mnemo::trainer {

struct ExperienceCounts {
  int searches = 0;   ///< furniture visits read
  int found = 0;      ///< (furniture, category) found observations
  int not_found = 0;  ///< (furniture, known type) not-found observations
  int instance_tasks = 0;  ///< "all" tasks that gave the stopping model an instance count
  int looks = 0;           ///< looks from the other side read into the miss model
  int look_seen = 0;       ///< objects the memory held there before those looks
  int look_found = 0;      ///< ... and objects they added
  int label_checks = 0;    ///< picks and visits that checked an entity the memory held (planning::LabelModel)
  int label_gone = 0;      ///< ... that found nothing of it
  int label_truths = 0;    ///< ... that said what it was (a pick that ran, a close look, a relabel)
};

/// Adds `record`'s searches to `model`.
ExperienceCounts LearnFromRecord(const records::EpisodeRecord& record, planning::LearnedLikelihood* model);

/// The step-success model's evidence from one record: every judged step, with the features the
/// planner had when it chose it (from the memory after the step before, and the episode so far),
/// and the preference pairs its tree holds (a failed step and the sibling that then reached its
/// target from the same state).
struct StepEvidence {
  std::vector<planning::StepSuccessModel::Example> examples;
  std::vector<planning::StepSuccessModel::Pair> pairs;
};
StepEvidence StepEvidenceFromRecord(const records::EpisodeRecord& record);

}  // namespace mnemo::trainer
