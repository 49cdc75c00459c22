// camera_source: the robot side (RGB-D + pose source; in simulation also the world).
//   camera_source --config deploy/config/camera_source.pbtxt [--set sim.home_seed=3] [--domain 5]
#include <cstdio>

#include "camera_source_node.h"
#include "core/shutdown.h"

int main(int argc, char** argv) {
  mnemo::InstallShutdownHandler();
  CLI::App app{"mnemo camera_source: RGB-D frames, robot state and (simulation) the world"};
  mnemo::ServiceArgs args;
  mnemo::AddServiceFlags(app, &args);
  CLI11_PARSE(app, argc, argv);

  mnemo::config::CameraSourceConfig config;
  mnemo::ConfigLoader loader;
  mnemo::ConfigError error;
  if (!mnemo::LoadServiceConfig(args, &config, &loader, &error) ||
      !mnemo::camera_source::ValidateConfig(config, loader, &error)) {
    std::fprintf(stderr, "camera_source: %s\n", error.ToString().c_str());
    return mnemo::kExitConfigError;
  }
  std::string err;
  auto runtime = mnemo::ServiceRuntime::Create("camera_source", config.service(), &err);
  if (!runtime) {
    std::fprintf(stderr, "camera_source: %s\n", err.c_str());
    return mnemo::kExitFailure;
  }
  int rc = mnemo::kExitFailure;
  {
    auto node = mnemo::camera_source::CameraSourceNode::Create(config, *runtime, &err);
    if (!node) {
      runtime->log().critical("{}", err);
      return mnemo::kExitFailure;
    }
    rc = node->Run();
  }
  runtime->log().info("stopped");
  return rc;
}
