#pragma once
// camera_source's DDS edge. The SIM backend is a simulated robot (SimService): it subscribes
// actions, tasks and episode assignments for its robot, hands them to the service on one worker
// thread, and publishes through the CameraEdge (frames, robot state, static map) and its own
// writers (action results, step and task feedback, ground truth). REPLAY and ROS2 are cameras
// alone (ReplayNode, Ros2CameraNode), run in its place.
#include <memory>
#include <string>
#include <variant>

#include "camera_edge.h"
#include "core/work_queue.h"
#include "dds/endpoint.h"
#include "mnemo/config/camera_source.pb.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "replay_node.h"
#include "ros2_backend.h"
#include "service/service_runtime.h"
#include "sim_service.h"

namespace mnemo::camera_source {

class CameraSourceNode : private SimPort {
 public:
  /// `runtime` is borrowed and must outlive the node.
  static std::unique_ptr<CameraSourceNode> Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                                  std::string* error);
  /// Readers first: no callback may push into a queue that is going away.
  ~CameraSourceNode();
  /// Runs until shutdown is requested; the exit code.
  int Run();

 private:
  using Input = std::variant<msg::Action, msg::Task, msg::EpisodeAssignment>;

  CameraSourceNode(const config::CameraSourceConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}
  bool InitSim(std::string* error);
  void Handle(Input& in);
  void PublishFrame(const SimFrame& f, const std::string& episode) override { edge_->PublishFrame(f, episode); }
  bool WaitForMemory(const std::string& episode, uint64_t frame_seq, bool any_frame) override {
    return edge_->WaitForMemory(episode, frame_seq, any_frame);
  }
  void PublishRobotState(const msg::RobotState& s) override { edge_->PublishRobotState(s); }
  void PublishGroundTruth(const msg::GroundTruth& g) override { ground_truth_->Write(g); }
  void PublishMap(const msg::StaticMap& m) override { edge_->PublishMap(m); }
  void PublishResult(const msg::ActionResult& r) override { results_->Write(r); }
  void PublishStepFeedback(const msg::StepFeedback& f) override { step_feedback_->Write(f); }
  void PublishTaskFeedback(const msg::TaskFeedback& f) override { task_feedback_->Write(f); }

  const config::CameraSourceConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<ReplayNode> replay_;  // backend REPLAY
  std::unique_ptr<Ros2CameraNode> ros2_;  // backend ROS2
  // Backend SIM:
  std::unique_ptr<CameraEdge> edge_;
  std::unique_ptr<SimService> sim_;  // worker thread only, after Init
  WorkQueue<Input> queue_;
  std::unique_ptr<dds::Writer<msg::GroundTruthPubSubType>> ground_truth_;  // sim.publish_ground_truth only
  std::unique_ptr<dds::Writer<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Writer<msg::StepFeedbackPubSubType>> step_feedback_;
  std::unique_ptr<dds::Writer<msg::TaskFeedbackPubSubType>> task_feedback_;
  // The processes that command this robot (FromOwner); outlive the readers.
  ServiceRuntime::ProcessOwnership planners_, commanders_;
  std::unique_ptr<dds::Reader<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::EpisodeAssignmentPubSubType>> assignments_;
};

}  // namespace mnemo::camera_source
