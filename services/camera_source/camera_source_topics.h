#pragma once
// What camera_source writes and reads (dds/contract.h): declared once, enforced when its endpoints
// are made, printed in the docs' topic table.
#include "dds/contract.h"

namespace mnemo::camera_source {

inline const dds::Endpoints& Endpoints() {
  using namespace dds::topics;
  static const dds::Endpoints e{"camera_source",
                                {{&kFrames, "publish_raw"},
                                 {&kLentFrames, "publish_lent"},
                                 {&kCompressedFrames, "publish_compressed"},
                                 {&kRobotState, ""},
                                 {&kStaticMap, ""},
                                 {&kActionResults, "SIM"},
                                 {&kStepFeedback, "SIM: the judge"},
                                 {&kTaskFeedback, "SIM: the judge"},
                                 {&kGroundTruth, "SIM, publish_ground_truth"},
                                 // ROS 2 mode's mirrors (ros2/mirrors.h); a ROS2 camera's driver has its own images and tf.
                                 {&kRosColorImage, "ros2, SIM or REPLAY"},
                                 {&kRosColorInfo, "ros2, SIM or REPLAY"},
                                 {&kRosDepthImage, "ros2, SIM or REPLAY"},
                                 {&kRosDepthInfo, "ros2, SIM or REPLAY"},
                                 {&kRosTf, "ros2, SIM or REPLAY"},
                                 {&kRosTfStatic, "ros2, SIM or REPLAY"},
                                 {&kRosDetections2D, "ros2"}},
                                {{&kActions, "SIM"},
                                 {&kTasks, "SIM: the judge"},
                                 {&kAssignments, "SIM"},
                                 {&kMemoryState, "SIM and REPLAY: backpressure acks"},
                                 // The ROS2 backend: a ROS 2 RGB-D camera (ros2/ros2_camera.h; names configurable).
                                 {&kRosCameraColor, "ROS2 backend"},
                                 {&kRosCameraDepth, "ROS2 backend"},
                                 {&kRosCameraInfo, "ROS2 backend"},
                                 {&kRosTf, "ROS2 backend"},
                                 {&kRosTfStatic, "ROS2 backend"}}};
  return e;
}

}  // namespace mnemo::camera_source
