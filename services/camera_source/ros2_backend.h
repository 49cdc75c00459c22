#pragma once
// camera_source's ROS2 backend: a ROS 2 RGB-D driver (RealSense, any that publishes colour,
// aligned depth, camera info and TF) as the robot's camera. Its frames go to the memory as any
// camera's; there is no simulated world, so no skills, judge or ground truth. The input side is
// common/ros2 (Ros2Camera, RgbdAssembler); this is the node's wiring.
#include <memory>
#include <string>

#include "camera_edge.h"
#include "core/config.h"
#include "mnemo/config/camera_source.pb.h"
#include "ros2/ros2_camera.h"
#include "service/service_runtime.h"

namespace mnemo::camera_source {

/// ValidateConfig (camera_source_config.h) and, for the ROS2 backend, its ROS 2 part: ROS 2
/// naming on, and the camera's topics and frames.
bool ValidateServiceConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error);

class Ros2CameraNode {
 public:
  static std::unique_ptr<Ros2CameraNode> Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                                std::string* error);
  /// Until shutdown: each assembled RGB-D frame out as a frame and a robot state.
  int Run();

 private:
  Ros2CameraNode(const config::CameraSourceConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}

  const config::CameraSourceConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<CameraEdge> edge_;
  std::unique_ptr<ros2::Ros2Camera> camera_;
};

}  // namespace mnemo::camera_source
