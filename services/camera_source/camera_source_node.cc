#include "camera_source_node.h"

#include "core/ids.h"
#include "core/stall_watch.h"
#include "dds/topics.h"

namespace mnemo::camera_source {

std::unique_ptr<CameraSourceNode> CameraSourceNode::Create(const config::CameraSourceConfig& config,
                                                           ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<CameraSourceNode> n(new CameraSourceNode(config, runtime));
  switch (config.backend()) {
    case config::CameraSourceConfig::REPLAY:
      n->replay_ = ReplayNode::Create(config, runtime, error);
      return n->replay_ ? std::move(n) : nullptr;
    case config::CameraSourceConfig::ROS2:
      n->ros2_ = Ros2CameraNode::Create(config, runtime, error);
      return n->ros2_ ? std::move(n) : nullptr;
    default:
      return n->InitSim(error) ? std::move(n) : nullptr;
  }
}

CameraSourceNode::~CameraSourceNode() {
  actions_.reset();
  tasks_.reset();
  assignments_.reset();
  edge_.reset();
}

bool CameraSourceNode::InitSim(std::string* error) {
  edge_ = CameraEdge::Create(config_, rt_, config_.sim().backpressure(), error);
  if (!edge_) return false;
  // The simulated robot takes episode assignments: it is a rollout worker, and its health says
  // which robot it is so the trainer can find it.
  rt_.health().SetRobotId(config_.robot_id());
  auto& p = rt_.participant();
  using namespace dds::topics;
  if (!(results_ = dds::Writer<msg::ActionResultPubSubType>::Create(p, kActionResults, error)) ||
      !(step_feedback_ = dds::Writer<msg::StepFeedbackPubSubType>::Create(p, kStepFeedback, error)) ||
      !(task_feedback_ = dds::Writer<msg::TaskFeedbackPubSubType>::Create(p, kTaskFeedback, error))) {
    return false;
  }
  if (config_.sim().publish_ground_truth() &&
      !(ground_truth_ = dds::Writer<msg::GroundTruthPubSubType>::Create(p, kGroundTruth, error))) {
    return false;
  }
  sim_ = std::make_unique<SimService>(config_, rt_.context(), static_cast<SimPort&>(*this));
  const std::string me = config_.robot_id();
  // Actions are validated here rather than by Subscribe: one that names this robot and has a
  // usable action_id but is otherwise malformed is answered with a failed result (its sender
  // must not wait for it); one that cannot be addressed is only counted and logged.
  //
  // Only one process commands this robot (FromOwner): its actions come from one planner, its
  // tasks and assignments from one commander (the trainer that hands it out, or the CLI); another
  // process on the domain cannot move it mid-episode.
  actions_ = dds::Reader<msg::ActionPubSubType>::CreateWithMeta(
      p, kActions,
      [this, me](const msg::Action& a, const dds::SampleMeta& meta) {
        std::string why;
        if (!ValidRobotId(a.robot_id(), &why) || !ValidId(a.action_id(), &why)) {
          rt_.Reject("rejected/mnemo/planner/actions/id", "action", "robot_id or action_id " + why);
          return;
        }
        if (a.robot_id() != me) return;  // another robot's
        if (!rt_.FromOwner(planners_, kActions.name, me, meta.writer, "the planner of " + me)) return;
        rt_.counters().Add("actions_received");
        queue_.Push(a);
      },
      error);
  tasks_ = rt_.SubscribeWithMeta<msg::TaskPubSubType>(kTasks, [this, me](const msg::Task& t, const dds::SampleMeta& meta) {
    if (t.robot_id() == me && rt_.FromOwner(commanders_, kTasks.name, me, meta.writer, "the commander of " + me)) queue_.Push(t);
  }, error);
  assignments_ = rt_.SubscribeWithMeta<msg::EpisodeAssignmentPubSubType>(kAssignments, [this, me](const msg::EpisodeAssignment& a,
                                                                                                 const dds::SampleMeta& meta) {
    if (a.robot_id() != me || !rt_.FromOwner(commanders_, kAssignments.name, me, meta.writer, "the commander of " + me)) return;
    // A new episode is waiting: the step in flight (a stale one, if this robot hung) stops
    // waiting for the memory, so the assignment is not held up behind it.
    edge_->acks().AssignmentArrived();
    queue_.Push(a);
  }, error);
  return actions_ && tasks_ && assignments_;
}

void CameraSourceNode::Handle(Input& in) {
  if (auto* a = std::get_if<msg::Action>(&in)) return sim_->OnAction(*a);
  if (auto* t = std::get_if<msg::Task>(&in)) return sim_->OnTask(*t);
  edge_->acks().AssignmentTaken();
  sim_->OnAssignment(std::get<msg::EpisodeAssignment>(in));
}

int CameraSourceNode::Run() {
  if (replay_) return replay_->Run();
  if (ros2_) return ros2_->Run();
  sim_->Start();
  rt_.AnnounceReady();
  // A rollout worker stopped past its lease is restarted as a new participant (StallWatch): its
  // episode in flight is given up either way, by the trainer once worker_lost_s passed.
  const StallWatch stall(rt_.participant().LeaseDurationS(), rt_.context());
  // Never take the robot down for one bad input.
  queue_.Run([this](Input& in) { Handle(in); }, [] {},
             [this](const std::exception& e) { rt_.Reject("inputs_rejected", "input", e.what()); });
  return stall.stalled() ? kExitFailure : kExitOk;
}

}  // namespace mnemo::camera_source
