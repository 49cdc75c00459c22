// planner: tasks in, steps (programs of skill calls with target states) out.
//   planner --config deploy/config/planner.pbtxt [--domain 5] [--set strategy=myopic-learned]
#include <cstdio>

#include "core/shutdown.h"
#include "planner_node.h"

int main(int argc, char** argv) {
  mnemo::InstallShutdownHandler();
  CLI::App app{"mnemo planner: model-based object search and rearrangement"};
  mnemo::ServiceArgs args;
  mnemo::AddServiceFlags(app, &args);
  CLI11_PARSE(app, argc, argv);
  mnemo::config::PlannerConfig config;
  mnemo::ConfigLoader loader;
  mnemo::ConfigError error;
  if (!mnemo::LoadServiceConfig(args, &config, &loader, &error) || !mnemo::planner::ValidateConfig(config, loader, &error)) {
    std::fprintf(stderr, "planner: %s\n", error.ToString().c_str());
    return mnemo::kExitConfigError;
  }
  std::string err;
  auto runtime = mnemo::ServiceRuntime::Create("planner", config.service(), &err);
  if (!runtime) {
    std::fprintf(stderr, "planner: %s\n", err.c_str());
    return mnemo::kExitFailure;
  }
  int rc = mnemo::kExitFailure;
  {
    auto node = mnemo::planner::PlannerNode::Create(config, *runtime, &err);
    if (!node) {
      std::fprintf(stderr, "planner: %s\n", err.c_str());
      return mnemo::kExitConfigError;
    }
    rc = node->Run();
  }
  runtime->log().info("stopped");
  return rc;
}
