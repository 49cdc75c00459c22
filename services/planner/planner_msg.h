#pragma once
// Between the planner's DDS messages and its core: pure conversions. What the planner reads of the
// static map (receptacles, their rooms, the occupancy grid), of the memory's state (what it knows
// of each object) and of a task (its goals), and the Action a step is published as.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mnemo/msg/memory.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/world.h"
#include "planning/prompts.h"
#include "planning/receptacle_map.h"
#include "task_planner.h"

namespace mnemo::planner {

/// False with `why` when the grid's cells are not width x height or its resolution is not > 0.
bool CheckStaticMap(const msg::StaticMap& m, std::string* why);
/// The receptacles of `m` (boxes in the world frame, metres, with their room's type) on its grid;
/// reachability is judged from `robot_xy` (world, metres). `m` passed CheckStaticMap.
std::unique_ptr<planning::ReceptacleMap> ReceptacleMapOf(const msg::StaticMap& m, const Eigen::Vector2d& robot_xy);
/// The furniture as the LLM program planner's prompt names it.
std::vector<planning::PromptFurniture> PromptHouseOf(const msg::StaticMap& m);
/// The task's goals; false with `why` for an unsupported predicate or none at all.
bool GoalsOf(const msg::Task& task, std::vector<Goal>* goals, std::string* why);
/// What the memory's state says of each object (and which receptacles are open).
MemoryView MemoryViewOf(const msg::MemoryState& state);

/// The Action of `step`, step `step_index` of `task` (action_id "<task_id>/<step_index>"), run on
/// policy `policy_version`.
msg::Action ActionOf(const Step& step, const msg::Task& task, const std::string& robot, const std::string& episode,
                     int step_index, uint32_t policy_version);

}  // namespace mnemo::planner
