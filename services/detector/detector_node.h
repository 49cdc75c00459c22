#pragma once
// The detector service's DDS edge: raw frames in (mnemo/camera/frames, by data-sharing on the
// robot), detections out (mnemo/perception/detections), one per frame it ran on.
//
// Threads: the frame reader's callback only queues a robot's frames, at most max_waiting_frames
// (2) each: a model slower than a live camera skips its older frames (counted as
// frames_skipped_busy), while a camera with back-pressure (2 frames in flight) loses none. One
// worker runs the model, oldest waiting frame first. Frames that carry detections of their own (the simulated camera's) are
// left alone. A model that fails (its runner died) ends the process with status 1, so that its
// launcher restarts it.
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "detector_service.h"
#include "dds/endpoint.h"
#include "mnemo/config/detector.pb.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "ros2/mirrors.h"
#include "core/robot_set.h"
#include "service/service_runtime.h"

namespace mnemo::detector {

class DetectorNode {
 public:
  static std::unique_ptr<DetectorNode> Create(const config::DetectorServiceConfig& config, ServiceRuntime& runtime,
                                              std::string* error);
  ~DetectorNode();
  int Run();

 private:
  DetectorNode(const config::DetectorServiceConfig& c, ServiceRuntime& rt) : config_(c), rt_(rt) {}
  bool Init(std::string* error);
  void OnFrame(const msg::Frame& f);
  /// The model on `f`; false when the model failed.
  bool Detect(const msg::Frame& f);

  config::DetectorServiceConfig config_;
  ServiceRuntime& rt_;
  RobotSet served_;
  std::unique_ptr<DetectorService> service_;
  std::mutex mutex_;
  std::condition_variable cv_;
  static constexpr size_t kMaxWaitingFrames = 2;
  std::map<std::string, std::deque<msg::Frame>> waiting_;  // per robot, frames for the model, oldest first
  msg::Detections out_;                       // worker only
  std::unique_ptr<dds::Writer<msg::DetectionsPubSubType>> detections_;
  std::unique_ptr<ros2::DetectionsMirror> mirror_;  // ROS 2 mode: vision_msgs/Detection2DArray, while read
  std::unique_ptr<dds::Reader<msg::FramePubSubType>> frames_;
};

}  // namespace mnemo::detector
