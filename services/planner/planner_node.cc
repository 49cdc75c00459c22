#include "planner_node.h"

#include "core/stall_watch.h"
#include "dds/topics.h"

namespace mnemo::planner {

std::unique_ptr<PlannerNode> PlannerNode::Create(const config::PlannerConfig& config, ServiceRuntime& runtime, std::string* error) {
  std::unique_ptr<PlannerNode> n(new PlannerNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

PlannerNode::~PlannerNode() {
  maps_.reset();
  memory_.reset();
  robots_.reset();
  truth_.reset();
  tasks_.reset();
  results_.reset();
  policy_.reset();
}

bool PlannerNode::Init(std::string* error) {
  service_ = PlannerService::Create(config_, rt_.context(), *this, error);
  if (!service_) return false;
  auto& p = rt_.participant();
  using namespace dds::topics;
  actions_ = dds::Writer<msg::ActionPubSubType>::Create(p, kActions, error);
  status_ = dds::Writer<msg::TaskStatusPubSubType>::Create(p, kTaskStatus, error);
  if (!actions_ || !status_) return false;
  auto push = [this](const auto& m) { queue_.Push(m); };
  maps_ = rt_.SubscribeOwned<msg::StaticMapPubSubType>(kStaticMap, [this](const auto& m, bool) { queue_.Push(m); }, error);
  memory_ = rt_.SubscribeOwned<msg::MemoryStatePubSubType>(kMemoryState, [this](const auto& m, bool took_over) {
    rt_.counters().Add("memory_states");
    queue_.Push(MemoryInput{m, took_over});
  }, error);
  robots_ = rt_.Subscribe<msg::RobotStatePubSubType>(kRobotState, push, error);
  // A robot's tasks come from one commander (the trainer that hands its episodes out, or the CLI).
  tasks_ = rt_.SubscribeWithMeta<msg::TaskPubSubType>(kTasks, [this](const msg::Task& t, const dds::SampleMeta& meta) {
    if (rt_.FromOwner(commanders_, kTasks.name, t.robot_id(), meta.writer, "the commander of " + t.robot_id())) queue_.Push(t);
  }, error);
  results_ = rt_.Subscribe<msg::ActionResultPubSubType>(kActionResults, push, error);
  if (config_.demonstrator()) {
    rt_.log().warn("demonstrator: searches by the privileged {} (for demonstrations, never for evaluation)", kGroundTruth.name);
    if (!(truth_ = rt_.Subscribe<msg::GroundTruthPubSubType>(kGroundTruth, push, error))) return false;
  }
  if (service_->follows_policy()) {
    // One trainer's policies: a second stack's trainer, or a forged update from any other process,
    // is refused while it is on the domain (its restart takes over at once).
    policy_ = rt_.SubscribeWithMeta<msg::PolicyUpdatePubSubType>(kPolicy, [this](const auto& u, const dds::SampleMeta& meta) {
      if (!rt_.FromOwner(trainers_, kPolicy.name, "policy", meta.writer, "the trainer whose policies this planner follows")) return;
      queue_.Push(PolicyInput{u, meta.writer});
    }, error);
    if (!policy_) return false;
  }
  return maps_ && memory_ && robots_ && tasks_ && results_;
}

void PlannerNode::Handle(Input& in) {
  std::visit(
      [this](auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, msg::StaticMap>) service_->OnMap(m);
        if constexpr (std::is_same_v<T, MemoryInput>) service_->OnMemory(m.state, m.new_owner);
        if constexpr (std::is_same_v<T, msg::RobotState>) service_->OnRobot(m);
        if constexpr (std::is_same_v<T, msg::Task>) service_->OnTask(m);
        if constexpr (std::is_same_v<T, msg::ActionResult>) service_->OnResult(m);
        if constexpr (std::is_same_v<T, PolicyInput>) service_->OnPolicy(m.update, m.writer);
        if constexpr (std::is_same_v<T, msg::GroundTruth>) service_->OnTruth(m);
      },
      in);
}

int PlannerNode::Run() {
  rt_.AnnounceReady();
  const StallWatch stall(rt_.participant().LeaseDurationS(), rt_.context());
  queue_.Run([this](Input& in) { Handle(in); }, [this] { service_->Tick(); },
             [this](const std::exception& e) { rt_.Reject("inputs_rejected", "input", e.what()); });
  return stall.stalled() ? kExitFailure : kExitOk;  // stalled past the lease: to be restarted
}

}  // namespace mnemo::planner
