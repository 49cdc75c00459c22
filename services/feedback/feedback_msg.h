#pragma once
// Pure conversions between the feedback service's messages and its stored records (records/
// episode.proto): what an episode's events become in its RLEF tree, and the EpisodeRecord message
// the trainer reads. No DDS entities: a message in, a record out.
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/records/episode.pb.h"

namespace mnemo::feedback {

records::GoalRecord ToRecord(const msg::GoalPredicate& g);
msg::GoalPredicate ToMsg(const records::GoalRecord& r);
/// A step as planned: its program, calls (skill names as the records spell them) and target state.
records::StepRecord ToRecord(const msg::Action& a);
/// The EpisodeRecord message of a stored record (what the trainer reads): its tree as nodes, and
/// the record itself serialised in `record`.
msg::EpisodeRecord ToMsg(const records::EpisodeRecord& r);

}  // namespace mnemo::feedback
