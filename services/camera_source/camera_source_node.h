#pragma once
// camera_source's DDS edge: subscribes actions, tasks and episode assignments for its robot,
// feeds them to the core (SimSource or a TUM replay) on one worker thread, and publishes frames,
// robot state, static map, action results, step/task feedback and (sim only) ground truth.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include "camera_source_config.h"
#include "dds/endpoint.h"
#include "mnemo/config/camera_source.pb.h"
#include "core/rate_limited_log.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/mirrors.h"
#include "ros2/ros2_camera.h"
#include "service/service_runtime.h"
#include "sim_source.h"
#include "tum_replay.h"

namespace mnemo::camera_source {

/// ValidateConfig (camera_source_config.h) and, for the ROS2 backend, ValidateRos2Backend.
bool ValidateServiceConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error);
/// The ROS2 backend's part of it (ros2_backend.cc).
bool ValidateRos2Backend(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error);

class CameraSourceNode {
 public:
  /// `runtime` is borrowed and must outlive the node.
  static std::unique_ptr<CameraSourceNode> Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                                  std::string* error);
  ~CameraSourceNode();
  /// Runs until shutdown is requested; the exit code.
  int Run();

 private:
  struct Input {
    enum Kind { kAction, kTask, kAssignment } kind;
    msg::Action action;
    msg::Task task;
    msg::EpisodeAssignment assignment;
  };
  CameraSourceNode(const config::CameraSourceConfig& config, ServiceRuntime& runtime);
  bool Init(std::string* error);
  void Push(Input in);
  void Handle(Input& in);
  void HandleAction(const msg::Action& action);
  void PublishFrame(const SimFrame& frame);
  void PublishWorld();  // the static map
  /// The episode's first view, then robot state and ground truth once the memory consumed it.
  void StartEpisodeView();
  /// The memory's acknowledgments (its mnemo/memory/state for this robot), for back-pressure.
  bool SubscribeMemoryAcks(std::string* error);
  /// Back-pressure (sim, and replay with replay.backpressure): waits until the memory serving this robot has the current episode and
  /// has consumed `frame_seq` (or, with `any_frame`, only has the episode). True at once when no
  /// memory is matched; false, counted and logged after memory_ack_timeout_s.
  bool WaitForMemory(uint64_t frame_seq, bool any_frame);
  /// Replaces the frames writer (counted as frame_writer_resets, logged with `why`) and waits up
  /// to 5 s for the readers the old one had. False when the new writer could not be made.
  bool ResetFramesWriter(const std::string& why);
  void PublishRobotState();
  void PublishGroundTruth();
  int RunReplay();
  /// The ROS2 backend (ros2_backend.cc): a ROS 2 driver's images and TF in, frames out.
  bool InitRos2(std::string* error);
  int RunRos2();
  /// The replay's episode: an empty static map (no rooms, furniture or grid: a recording has no
  /// prior layout), so that the memory starts the episode from nothing.
  void PublishReplayMap();
  void Reject(const std::string& what, const std::string& why);

  config::CameraSourceConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<SimSource> sim_;
  std::string episode_id_ = "episode_0";
  std::string task_id_;

  std::unique_ptr<dds::Writer<msg::FramePubSubType>> frames_;  // worker thread; re-created by ResetFramesWriter
  std::unique_ptr<dds::Writer<msg::CompressedFramePubSubType>> compressed_;
  std::unique_ptr<dds::Writer<msg::RobotStatePubSubType>> robot_state_;
  std::unique_ptr<dds::Writer<msg::StaticMapPubSubType>> static_map_;
  std::unique_ptr<dds::Writer<msg::GroundTruthPubSubType>> ground_truth_;
  std::unique_ptr<dds::Writer<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Writer<msg::StepFeedbackPubSubType>> step_feedback_;
  std::unique_ptr<dds::Writer<msg::TaskFeedbackPubSubType>> task_feedback_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::EpisodeAssignmentPubSubType>> assignments_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_acks_;  // sim back-pressure
  std::unique_ptr<ros2::FrameMirror> frame_mirror_;  // ROS 2 mode: images, camera info, tf, detections
  std::unique_ptr<ros2::Ros2Camera> ros2_camera_;    // the ROS2 backend's input

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Input> queue_;
  msg::Frame frame_msg_;  // reused: megabytes
  uint64_t last_frame_seq_ = 0;
  uint64_t episode_first_seq_ = 0;
  std::mutex ack_mutex_;
  std::condition_variable ack_cv_;
  int assignments_waiting_ = 0;  // received, not yet handled (ack_mutex_)
  std::string ack_episode_;  // the memory's, for this robot
  uint64_t ack_frame_ = 0;
  uint64_t acks_heard_ = 0;  // memory states for this robot, ever (ack_mutex_)
  int silent_waits_ = 0;     // consecutive memory waits that timed out with no state heard (worker thread)
  RateLimitedLog ack_log_;
  Ownership ack_owners_;  // touched only by memory_acks_' callback
  std::atomic<const dds::ReaderBase*> ack_reader_{nullptr};
  std::chrono::steady_clock::time_point next_frame_{};
};

}  // namespace mnemo::camera_source
