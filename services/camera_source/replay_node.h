#pragma once
// camera_source's REPLAY backend: a recorded TUM RGB-D folder (rgb.txt, depth.txt,
// groundtruth.txt, optional camera.json) played as the robot's camera, at the recording's frame
// rate, with the memory's back-pressure when replay.backpressure is on. A recording has no prior
// layout: its episode is announced by an empty static map, and the memory starts from nothing.
#include <memory>
#include <string>

#include "camera_edge.h"
#include "mnemo/config/camera_source.pb.h"
#include "service/service_runtime.h"

namespace mnemo::camera_source {

class ReplayNode {
 public:
  static std::unique_ptr<ReplayNode> Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                            std::string* error);
  /// Plays the folder (once, or in a loop), then waits for shutdown; kExitConfigError when the
  /// folder does not load.
  int Run();

 private:
  ReplayNode(const config::CameraSourceConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}
  /// The episode's empty map, acknowledged by the memory before the first frame (as in simulation).
  void PublishMap();

  const config::CameraSourceConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<CameraEdge> edge_;
  std::string episode_id_;
};

}  // namespace mnemo::camera_source
