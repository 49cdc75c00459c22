#pragma once
// camera_source's ROS2 backend, its DDS side: readers of a ROS 2 RGB-D driver's colour and
// aligned depth images, camera info, /tf and /tf_static (names and reliability from
// config::Ros2CameraConfig), fed to an RgbdAssembler; complete frames wait in a queue for the
// node's thread. Needs a participant in ROS 2 mode.
//
// Ownership: borrows the participant and counters, which must outlive it. Reader callbacks run
// on Fast DDS's threads and only convert and queue.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include "core/counters.h"
#include "dds/endpoint.h"
#include "mnemo/config/ros2_camera.pb.h"
#include "ros2/rgbd_assembler.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace mnemo::ros2 {

/// Checks the config; false with the field (under "ros2.") and why.
bool ValidateRos2Camera(const config::Ros2CameraConfig& c, std::string* field, std::string* why);

class Ros2Camera {
 public:
  /// The readers exist when it returns. `reject` is told of every refused input (see
  /// RgbdAssembler::Reject); inputs are counted as "ros2_camera/<stream>" in `counters`.
  static std::unique_ptr<Ros2Camera> Create(dds::Participant& participant, const config::Ros2CameraConfig& config,
                                            Counters* counters, RgbdAssembler::Reject reject, std::string* error);
  ~Ros2Camera();

  /// The next complete frame, waiting up to `timeout`; false when none came (pairs whose pose
  /// is overdue are rejected then too).
  bool Next(RgbdFrame* out, std::chrono::milliseconds timeout);
  /// Colour images matched from a driver (0: no driver seen yet).
  size_t color_writers() const;

 private:
  explicit Ros2Camera(const RgbdAssembler::Options& o, RgbdAssembler::Reject reject) : assembler_(o, std::move(reject)) {}
  // Under mutex_: what the assembler finished goes to the queue.
  void Collect();

  Counters* counters_ = nullptr;
  std::mutex mutex_;
  std::condition_variable cv_;
  RgbdAssembler assembler_;
  std::deque<RgbdFrame> ready_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::dds_::Image_PubSubType>> color_, depth_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::dds_::CameraInfo_PubSubType>> info_;
  std::unique_ptr<dds::Reader<tf2_msgs::msg::dds_::TFMessage_PubSubType>> tf_, tf_static_;
};

}  // namespace mnemo::ros2
