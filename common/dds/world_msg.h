#pragma once
// Conversions between the simulated world's task types and their DDS messages, written once for
// every process that sends or judges tasks (the CLI, camera_source, feedback, tests).
#include <string>
#include <vector>

#include "mnemo/msg/planning.h"
#include "world/tasks.h"

namespace mnemo::dds {

/// The Task message for `robot`'s episode; its task_id is the episode id.
msg::Task TaskToMsg(const world::Task& task, const std::string& robot, const std::string& episode);

std::vector<world::Predicate> GoalsToWorld(const std::vector<msg::GoalPredicate>& goals);

}  // namespace mnemo::dds
