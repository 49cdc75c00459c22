// planner: tasks in, steps (programs of skill calls with target states) out.
//   planner --config deploy/config/planner.pbtxt [--domain 5] [--set strategy=myopic-learned]
#include "planner_config.h"
#include "planner_node.h"
#include "planner_topics.h"
#include "service/service_main.h"

int main(int argc, char** argv) {
  return mnemo::RunServiceMain<mnemo::config::PlannerConfig, mnemo::planner::PlannerNode>(
      argc, argv, "planner", "mnemo planner: model-based object search and rearrangement", mnemo::planner::ValidateConfig,
      mnemo::planner::Endpoints());
}
