#include "memory_node.h"

#include <chrono>

#include <opencv2/core/utility.hpp>

#include "core/stall_watch.h"
#include "dds/plain_frame.h"
#include "dds/topics.h"

namespace mnemo::memory {

std::unique_ptr<MemoryNode> MemoryNode::Create(const config::MemoryConfig& config, ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<MemoryNode> n(new MemoryNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

MemoryNode::~MemoryNode() {
  policy_.reset();
  detections_.reset();
  maps_.reset();
  frames_.reset();
  lent_frames_.reset();
  robot_states_.reset();
  actions_.reset();
  results_.reset();
  service_.reset();
}

bool MemoryNode::Init(std::string* error) {
  // The memory's OpenCV work is a distance transform per segment, well under a millisecond.
  // OpenCV's TBB pool woke a worker for each one, and the worker then spun in sched_yield:
  // 140k calls per 24 episodes (perf trace on `bench scale`), on the core that camera_source
  // needs. One thread gives the same pixels: the transform's passes do not depend on the split.
  cv::setNumThreads(1);
  auto& p = rt_.participant();
  using namespace dds::topics;
  updates_ = dds::Writer<msg::MemoryUpdatePubSubType>::Create(p, kMemoryUpdates, error);
  state_ = dds::Writer<msg::MemoryStatePubSubType>::Create(p, kMemoryState, error);
  if (!updates_ || !state_) return false;
  if (p.ros2() && !(markers_ = ros2::MemoryMirror::Create(p, &rt_.counters(), error))) return false;
  service_ = MemoryService::Create(config_, rt_.context(), *this, error);
  if (!service_) return false;
  service_->Resume();
  queue_.Bound(
      static_cast<size_t>(config_.max_queued_frames()), [](const Input& in) { return std::holds_alternative<msg::Frame>(in); },
      [this](const Input& in) {
        // A live source outruns the worker: the newest frames are kept, the drop counted and logged.
        const auto& old = std::get<msg::Frame>(in);
        rt_.counters().Add("frames_dropped");
        drop_log_.Warn(rt_.log(), "dropped frame " + std::to_string(old.seq()) + " of " + old.robot_id().to_string() +
                                      ": more than max_queued_frames=" + std::to_string(config_.max_queued_frames()) +
                                      " waiting (the source is faster than the memory)");
      });
  // A robot's map, pose, frames and results are its camera_source's, its actions its planner's
  // and its detections its detector's (FromOwner): another process on the domain (a second stack,
  // a `mnemo play` of an earlier run with the same episode ids) cannot reset or feed its memory.
  auto from = [this](ServiceRuntime::ProcessOwnership& owners, const dds::TopicSpec& topic, const char* role) {
    return [this, &owners, topic, role](const auto& m, const dds::SampleMeta& meta) {
      const std::string robot = RobotOf(m);
      if (rt_.FromOwner(owners, topic.name, robot, meta.writer, std::string("the ") + role + " of " + robot)) queue_.Push(m);
    };
  };
  maps_ = rt_.SubscribeWithMeta<msg::StaticMapPubSubType>(kStaticMap, from(cameras_, kStaticMap, "camera_source"), error);
  frames_ = rt_.SubscribeWithMeta<msg::FramePubSubType>(kFrames, from(cameras_, kFrames, "camera_source"), error);
  const bool with_color = config_.proposer() == "vlm";  // the geometric proposer reads depth, mask and boxes
  lent_frames_ = rt_.SubscribeLent<msg::PlainFramePubSubType, msg::Frame>(
      kLentFrames,
      [with_color](const msg::PlainFrame& plain, msg::Frame* f, std::string* why) { return dds::FrameOfPlain(plain, with_color, f, why); },
      [this](msg::Frame& f, const dds::SampleMeta& meta) {
        const std::string robot = RobotOf(f);
        if (!rt_.FromOwner(cameras_, kLentFrames.name, robot, meta.writer, "the camera_source of " + robot)) return;
        rt_.counters().Add("frames_lent");  // of all frames received: the rest came copied
        queue_.Push(std::move(f));
      },
      error);
  robot_states_ = rt_.SubscribeWithMeta<msg::RobotStatePubSubType>(kRobotState, from(cameras_, kRobotState, "camera_source"), error);
  actions_ = rt_.SubscribeWithMeta<msg::ActionPubSubType>(kActions, from(planners_, kActions, "planner"), error);
  results_ = rt_.SubscribeWithMeta<msg::ActionResultPubSubType>(kActionResults, from(cameras_, kActionResults, "camera_source"), error);
  detections_ = rt_.SubscribeWithMeta<msg::DetectionsPubSubType>(kDetections, from(detectors_, kDetections, "detector"), error);
  if (config_.follow_policy()) {
    // One trainer's policies: another stack's trainer, or a forged update, is refused while it is
    // on the domain (its restart takes over at once).
    policy_ = rt_.SubscribeWithMeta<msg::PolicyUpdatePubSubType>(kPolicy, [this](const auto& u, const dds::SampleMeta& meta) {
      if (rt_.FromOwner(trainers_, kPolicy.name, "policy", meta.writer, "the trainer whose policies this memory follows")) {
        queue_.Push(PolicyInput{u, meta.writer});
      }
    }, error);
    if (!policy_) return false;
  }
  return maps_ && frames_ && lent_frames_ && robot_states_ && actions_ && results_ && detections_;
}

void MemoryNode::Handle(Input& in) {
  std::visit(
      [this](auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, msg::StaticMap>) service_->OnStaticMap(m);
        if constexpr (std::is_same_v<T, msg::Frame>) service_->OnFrame(m);
        if constexpr (std::is_same_v<T, msg::RobotState>) service_->OnRobotState(m);
        if constexpr (std::is_same_v<T, msg::Action>) service_->OnAction(m);
        if constexpr (std::is_same_v<T, msg::ActionResult>) service_->OnResult(m);
        if constexpr (std::is_same_v<T, msg::Detections>) service_->OnDetections(m);
        if constexpr (std::is_same_v<T, PolicyInput>) service_->OnPolicy(m.update, m.writer);
      },
      in);
}

double MemoryNode::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void MemoryNode::PublishUpdate(const msg::MemoryUpdate& u) {
  if (!updates_->Write(u)) WriteFailed(u.robot_id(), dds::topics::kMemoryUpdates.name);
}

void MemoryNode::PublishState(const msg::MemoryState& s) {
  if (!state_->Write(s)) WriteFailed(s.robot_id(), dds::topics::kMemoryState.name);
  if (markers_) markers_->OnState(s);
}

void MemoryNode::WriteFailed(const std::string& robot, std::string_view topic) {
  rt_.counters().Add("writes_failed/" + std::string(topic));
  write_log_.Warn(rt_.log(), robot + ": DDS refused a sample on " + std::string(topic));
}

int MemoryNode::Run() {
  rt_.AnnounceReady();
  // Frames whose detections did not come within detections_wait_s go out when the queue is idle.
  const StallWatch stall(rt_.participant().LeaseDurationS(), rt_.context());
  queue_.Run([this](Input& in) { Handle(in); }, [this] { service_->Tick(); },
             [this](const std::exception& e) { rt_.Reject("inputs_rejected", "input", e.what()); });
  return stall.stalled() ? kExitFailure : kExitOk;  // stalled past the lease: to be restarted
}

}  // namespace mnemo::memory
