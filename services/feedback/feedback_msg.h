#pragma once
// Pure conversions between the feedback service's messages and its stored records (records/
// episode.proto): what an episode's events become in its RLEF tree, and the EpisodeRecord message
// the trainer reads. No DDS entities: a message in, a record out.
#include <vector>

#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "mnemo/records/episode.pb.h"

namespace mnemo::feedback {

records::GoalRecord ToRecord(const msg::GoalPredicate& g);
msg::GoalPredicate ToMsg(const records::GoalRecord& r);
/// A step as planned: its program, calls (skill names as the records spell them) and target state.
records::StepRecord ToRecord(const msg::Action& a);
/// The EpisodeRecord message of a stored record (what the trainer reads): its tree as nodes, and
/// the record itself serialised in `record`.
msg::EpisodeRecord ToMsg(const records::EpisodeRecord& r);
/// The judge's verdict as the record keeps it.
records::OutcomeRecord ToRecord(const msg::TaskFeedback& f);
/// The static map's furniture, each with its room's type ("room" for a room the map does not list).
std::vector<records::FurnitureRecord> FurnitureOf(const msg::StaticMap& m);
/// What the memory believes of the movable objects: one sighting per relation (on/in a
/// receptacle), and one for an object held with none; static entities (furniture) left out.
std::vector<records::Sighting> SightingsOf(const msg::MemoryState& m);

}  // namespace mnemo::feedback
