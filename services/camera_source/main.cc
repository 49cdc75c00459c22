// camera_source: the robot side (RGB-D + pose source; in simulation also the world).
//   camera_source --config deploy/config/camera_source.pbtxt [--set sim.home_seed=3] [--domain 5]
#include "camera_source_node.h"
#include "camera_source_topics.h"
#include "service/service_main.h"

int main(int argc, char** argv) {
  return mnemo::RunServiceMain<mnemo::config::CameraSourceConfig, mnemo::camera_source::CameraSourceNode>(
      argc, argv, "camera_source", "mnemo camera_source: RGB-D frames, robot state and (simulation) the world",
      mnemo::camera_source::ValidateServiceConfig,
      mnemo::camera_source::Endpoints());
}
