#pragma once
// The skill vocabulary of mnemo/planner/actions (msg::Skill) and its text names, in one place
// (and the room types' names, which learned models key on):
// the planner writes calls by name, the memory reads what a call implies by name, camera_source
// maps them onto the world's skills by name.
#include <string>

#include "core/failure_cause.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/world.h"

namespace mnemo::dds {

/// "navigate", "explore", "open", "close", "pick", "place", "wait", "done"; nullptr for a value
/// outside the enum (a malformed sample).
const char* SkillName(msg::Skill skill);
/// The inverse; false for an unknown name.
bool ParseSkill(const std::string& name, msg::Skill* out);

/// The room type's name as likelihood models key it: "kitchen", "living_room", "bedroom",
/// "bathroom"; "room" for any other value.
std::string RoomTypeName(msg::RoomType type);

/// A failure's cause on the wire and back (the two enums have the same order; an out-of-range
/// value from the wire reads as kBadCall).
msg::FailureCause ToMsg(FailureCause cause);
FailureCause FromMsg(msg::FailureCause cause);

}  // namespace mnemo::dds
