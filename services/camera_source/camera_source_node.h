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

#include "dds/endpoint.h"
#include "mnemo/config/camera_source.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "service/service_runtime.h"
#include "sim_source.h"
#include "tum_replay.h"

namespace mnemo::camera_source {

/// Checks the config; the error names the field and the line that set it.
bool ValidateConfig(const config::CameraSourceConfig& c, const ConfigLoader& loader, ConfigError* error);

/// Core options from the config.
SimOptions SimOptionsFromConfig(const config::CameraSourceConfig& c);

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
  void PublishWorld();  // static map, robot state, ground truth
  void PublishRobotState();
  void PublishGroundTruth();
  int RunReplay();
  void Reject(const std::string& what, const std::string& why);

  config::CameraSourceConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<SimSource> sim_;
  std::string episode_id_ = "episode_0";
  std::string task_id_;

  std::unique_ptr<dds::Writer<msg::FramePubSubType>> frames_;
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

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Input> queue_;
  msg::Frame frame_msg_;  // reused: megabytes
  uint64_t last_frame_seq_ = 0;
  std::chrono::steady_clock::time_point next_frame_{};
};

}  // namespace mnemo::camera_source
