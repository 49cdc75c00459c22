#pragma once
// The planner service's DDS edge. Multi-tenant by robot: per robot the static map (receptacles,
// distances), the latest memory state, the task and a TaskPlanner. A step is published as an
// Action; after its result the planner waits until the memory has processed the step's frames
// (ActionResult.last_frame_seq) and its effects (held/placed), then plans the next one. A new
// likelihood model (policy update) is taken between episodes.
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "core/robot_set.h"
#include "dds/endpoint.h"
#include "mnemo/config/planner.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "service/service_runtime.h"
#include "step_gate.h"
#include "llm_planner.h"
#include "planner_config.h"
#include "planning/llm_likelihood.h"
#include "planning/step_model.h"
#include "task_planner.h"

namespace mnemo::planner {

class PlannerNode {
 public:
  static std::unique_ptr<PlannerNode> Create(const config::PlannerConfig& config, ServiceRuntime& runtime, std::string* error);
  ~PlannerNode();
  int Run();

 private:
  struct Tenant {
    std::optional<msg::StaticMap> static_map;
    std::unique_ptr<planning::ReceptacleMap> map;  // built at task start, from where the robot is
    std::string episode;
    std::optional<msg::MemoryState> memory;
    std::optional<msg::MemoryState> next_memory;  // of an episode whose map has not come yet
    Eigen::Vector2d robot_xy = Eigen::Vector2d::Zero();
    std::string robot_episode;           // the episode robot_xy belongs to
    std::optional<msg::Task> task;       // the task being worked on
    std::optional<msg::Task> pending;    // arrived before the map, or before its policy version
    std::chrono::steady_clock::time_point pending_since;
    std::unique_ptr<StepPlanner> planner;   // TaskPlanner, or LlmPlanner (program_planner: llm)
    LlmPlannerCounts llm_seen;             // of `planner`, already added to the counters
    std::shared_ptr<const planning::LikelihoodProvider> likelihood;  // fixed for the episode
    uint32_t policy_version = 0;  // of `likelihood` and `step_model`: what the episode's actions carry
    std::shared_ptr<const planning::StepSuccessModel> step_model;    // fixed for the episode; may be null
    std::map<std::string, std::vector<std::string>> truth;           // demonstrator: type -> furniture ids holding it
    std::optional<RobotProgress> robot;  // of the newest robot state
    std::optional<TruthProgress> truth_progress;  // demonstrator: of the newest ground truth
    Step step;                           // in flight
    std::string action_id;               // in flight, empty when none
    int step_index = 0;
    StepGate gate;                       // armed while waiting to plan the next step
  };
  struct Input {
    enum Kind { kMap, kMemory, kRobot, kTask, kResult, kPolicy, kTruth } kind;
    msg::StaticMap map;
    msg::MemoryState memory;
    msg::RobotState robot;
    msg::Task task;
    msg::ActionResult result;
    msg::PolicyUpdate policy;
    msg::GroundTruth truth;  // demonstrator only
    bool new_owner = false;  // kMemory: from a writer that just took the robot's memory over
    std::string writer;      // kPolicy: the trainer's writer (SampleMeta::writer)
  };
  PlannerNode(const config::PlannerConfig& c, ServiceRuntime& rt) : config_(c), rt_(rt) {
    std::string ignored;  // validated with the config: ValidateConfig
    served_.Parse(config_.robots(), &ignored);
  }
  bool Init(std::string* error);
  void Push(Input in);
  void Handle(Input& in);
  // One per input kind, on the worker thread.
  void OnMap(const Input& in);
  void OnRobot(const Input& in);
  void OnMemory(const Input& in);
  void OnTask(const Input& in);
  void OnResult(const Input& in);
  void OnTruth(const Input& in);
  void OnPolicy(const Input& in);
  /// The robot's tenant, made on first use; nullptr (refused, counted) past max_robots.
  Tenant* TenantFor(const std::string& robot);
  void StartTask(const std::string& robot, Tenant& t, const msg::Task& task);
  bool BuildMap(Tenant& t);
  /// Starts the pending task once its episode's map, robot pose and policy version are in.
  void MaybeStartPending(const std::string& robot, Tenant& t);
  void PlanNext(const std::string& robot, Tenant& t);
  /// Arms the gate: the next step is planned once memory and robot state show `expect`.
  void WaitThenPlan(const std::string& robot, Tenant& t, StepGate::Expect expect);
  /// Plans if the gate opened (or timed out: counted, logged).
  void PlanIfReady(const std::string& robot, Tenant& t);
  void Status(const std::string& robot, const Tenant& t, msg::TaskState state, const std::string& message);
  void Reject(const std::string& what, const std::string& why);
  /// The model client's and planner's counts into health.
  void ExportModelCounters(Tenant& t);
  /// The policy's step-success model, when it has one and config step_model is on; false with
  /// `error` when it is corrupt (then nothing changes).
  bool TakeStepModel(const records::LikelihoodModel& model, std::string* error);

  config::PlannerConfig config_;
  RobotSet served_;  // config_.robots(), parsed once (validated with the config)
  ServiceRuntime& rt_;
  PlannerOptions options_;
  std::shared_ptr<const planning::LikelihoodProvider> likelihood_;  // the newest
  std::shared_ptr<const planning::StepSuccessModel> step_model_;    // the newest policy's, null without
  std::shared_ptr<llm::ChatClient> llm_;                            // likelihood or program_planner llm
  std::shared_ptr<planning::LlmLikelihood::Shared> llm_likelihood_;  // likelihood llm: answers across policies
  uint32_t policy_version_ = 0;
  std::map<std::string, Tenant> tenants_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Input> queue_;
  std::unique_ptr<dds::Writer<msg::ActionPubSubType>> actions_;
  std::unique_ptr<dds::Writer<msg::TaskStatusPubSubType>> status_;
  std::unique_ptr<dds::Reader<msg::StaticMapPubSubType>> maps_;
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> robots_;
  std::unique_ptr<dds::Reader<msg::GroundTruthPubSubType>> truth_;  // demonstrator only
  std::unique_ptr<dds::Reader<msg::TaskPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::ActionResultPubSubType>> results_;
  // The newest policy version adopted from each trainer writer. A trainer's versions only go up:
  // an older one from the same writer is a replay and refused, the same one again is ignored. A
  // restarted trainer is a new writer and starts its own count.
  std::map<std::string, uint32_t> policy_version_by_writer_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_;
  // Each touched only by its reader's callback (one at a time per reader).
  Ownership map_owners_, memory_owners_;
  std::atomic<const dds::ReaderBase*> map_reader_{nullptr}, memory_reader_{nullptr};
};

}  // namespace mnemo::planner
