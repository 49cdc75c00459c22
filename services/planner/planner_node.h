#pragma once
// The planner service's DDS edge: the readers push each input onto one work queue (ownership of a
// robot's map and memory state checked first), and its worker hands them to the PlannerService in
// arrival order. Steps go out on mnemo/planner/actions, task states on mnemo/planner/task_status.
#include <atomic>
#include <memory>
#include <string>
#include <variant>

#include "core/work_queue.h"
#include "dds/endpoint.h"
#include "mnemo/config/planner.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "planner_service.h"
#include "service/service_runtime.h"

namespace mnemo::planner {

class PlannerNode : private PlannerPort {
 public:
  static std::unique_ptr<PlannerNode> Create(const config::PlannerConfig& config, ServiceRuntime& runtime, std::string* error);
  /// The readers go first: their callbacks use the queue.
  ~PlannerNode();
  int Run();

 private:
  struct MemoryInput {
    msg::MemoryState state;
    bool new_owner = false;  // from a writer that just took the robot's memory over
  };
  struct PolicyInput {
    msg::PolicyUpdate update;
    std::string writer;  // the trainer's writer (SampleMeta::writer)
  };
  using Input = std::variant<msg::StaticMap, MemoryInput, msg::RobotState, msg::Task, msg::ActionResult, PolicyInput,
                             msg::GroundTruth>;

  PlannerNode(const config::PlannerConfig& c, ServiceRuntime& rt) : config_(c), rt_(rt) {}
  bool Init(std::string* error);
  void Handle(Input& in);
  void PublishAction(const msg::Action& a) override { actions_->Write(a); }
  void PublishStatus(const msg::TaskStatus& s) override { status_->Write(s); }

  config::PlannerConfig config_;
  ServiceRuntime& rt_;
  std::unique_ptr<PlannerService> service_;  // worker thread only, after Init
  WorkQueue<Input> queue_;
  std::unique_ptr<dds::Writer<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Writer<msg::TaskStatusPubSubType>> status_;
  // The process whose policies the planner follows (key "policy"); outlives the readers. A robot's
  // map is its camera_source's and its memory state its memory's (SubscribeOwned).
  ServiceRuntime::ProcessOwnership trainers_;
  ServiceRuntime::ProcessOwnership commanders_;  // per robot, who gives it tasks
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> robots_;
  std::unique_ptr<dds::Reader<msg::GroundTruthPubSubType>> truth_;  // demonstrator only
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_;  // likelihood learned or llm only
};

}  // namespace mnemo::planner
