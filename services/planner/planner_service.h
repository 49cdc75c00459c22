#pragma once
// The planner service without DDS. Multi-tenant by robot: per robot the static map (receptacles,
// distances), the latest memory state, the task and a step planner (TaskPlanner, or LlmPlanner).
// A step goes out as an Action; after its result the planner waits (StepGate) until the memory
// has processed the step's frames (ActionResult.last_frame_seq) and its effects (held/placed),
// then plans the next one. A new policy (likelihoods and the step-success model) is taken between
// episodes: an episode runs on the policy it started with, and its actions carry that version.
//
// Inputs come in arrival order on one thread (PlannerNode's work queue); Tick() runs the timers:
// a memory that never catches up, a policy that never comes.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/policy_versions.h"
#include "core/service_context.h"
#include "core/tenants.h"
#include "llm_planner.h"
#include "mnemo/config/planner.pb.h"
#include "mnemo/msg/memory.h"
#include "mnemo/msg/planning.h"
#include "mnemo/msg/training.h"
#include "mnemo/msg/world.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/llm_likelihood.h"
#include "planning/step_model.h"
#include "step_gate.h"
#include "task_planner.h"

namespace mnemo::planner {

/// Where the planner's messages go (the node: DDS writers).
class PlannerPort {
 public:
  virtual ~PlannerPort() = default;
  virtual void PublishAction(const msg::Action& a) = 0;
  virtual void PublishStatus(const msg::TaskStatus& s) = 0;
};

class PlannerService {
 public:
  /// `config` passed ValidateConfig. nullptr with `error` when the starting policy
  /// (likelihood_file) does not load or the model client cannot be made. `ctx` and `port` outlive
  /// the service.
  static std::unique_ptr<PlannerService> Create(const config::PlannerConfig& config, ServiceContext& ctx, PlannerPort& port,
                                                std::string* error);

  void OnMap(const msg::StaticMap& m);
  void OnRobot(const msg::RobotState& r);
  /// `new_owner`: from a writer that just took the robot's memory over (a restarted memory: its
  /// versions start again).
  void OnMemory(const msg::MemoryState& m, bool new_owner);
  void OnTask(const msg::Task& t);
  void OnResult(const msg::ActionResult& r);
  /// The privileged ground truth (demonstrator only: the oracle's search).
  void OnTruth(const msg::GroundTruth& g);
  /// A policy update from the trainer whose writer is `writer` (its versions only go up).
  void OnPolicy(const msg::PolicyUpdate& u, const std::string& writer);
  /// Plans where the memory wait ran out; starts tasks whose policy wait ran out.
  void Tick();

  /// Whether the service takes policy updates (likelihood learned or llm).
  bool follows_policy() const;
  uint32_t policy_version() const { return policy_version_; }

 private:
  struct Tenant {
    std::optional<msg::StaticMap> static_map;
    std::unique_ptr<planning::ReceptacleMap> map;  // built at task start, from where the robot is
    std::string episode;
    std::optional<msg::MemoryState> memory;
    std::optional<msg::MemoryState> next_memory;  // of an episode whose map has not come yet
    Eigen::Vector2d robot_xy = Eigen::Vector2d::Zero();
    std::string robot_episode;         // the episode robot_xy belongs to
    std::optional<msg::Task> task;     // the task being worked on
    bool ever_tasked = false;          // any task came for this robot (then never evicted)
    std::optional<msg::Task> pending;  // arrived before the map, or before its policy version
    std::chrono::steady_clock::time_point pending_since;
    std::unique_ptr<StepPlanner> planner;  // TaskPlanner, or LlmPlanner (program_planner: llm)
    LlmPlannerCounts llm_seen;             // of `planner`, already added to the counters
    std::shared_ptr<const planning::LikelihoodProvider> likelihood;  // fixed for the episode
    uint32_t policy_version = 0;  // of `likelihood` and `step_model`: what the episode's actions carry
    std::shared_ptr<const planning::StepSuccessModel> step_model;  // fixed for the episode; may be null
    std::map<std::string, std::vector<std::string>> truth;         // demonstrator: type -> furniture ids holding it
    std::optional<RobotProgress> robot;           // of the newest robot state
    std::optional<TruthProgress> truth_progress;  // demonstrator: of the newest ground truth
    Step step;                                    // in flight
    std::string action_id;                        // in flight, empty when none
    int step_index = 0;
    StepGate gate;  // armed while waiting to plan the next step
  };

  PlannerService(const config::PlannerConfig& c, ServiceContext& ctx, PlannerPort& port);
  bool Init(std::string* error);
  void StartTask(const std::string& robot, Tenant& t, const msg::Task& task);
  /// Starts the pending task once its episode's map, robot pose and policy version are in.
  void MaybeStartPending(const std::string& robot, Tenant& t);
  void PlanNext(const std::string& robot, Tenant& t);
  /// Arms the gate: the next step is planned once memory and robot state show `expect`.
  void WaitThenPlan(const std::string& robot, Tenant& t, StepGate::Expect expect);
  /// Plans if the gate opened (or timed out: counted, logged).
  void PlanIfReady(const std::string& robot, Tenant& t);
  void Status(const std::string& robot, const Tenant& t, msg::TaskState state, const std::string& message);
  void Reject(const std::string& what, const std::string& why) { ctx_.Reject("inputs_rejected", what, why); }
  /// The model client's and planner's counts into the counters.
  void ExportModelCounters(Tenant& t);
  /// The policy's step-success model, when it has one and config step_model is on; false with
  /// `error` when it is corrupt (then nothing changes).
  bool TakeStepModel(const records::LikelihoodModel& model, std::string* error);

  config::PlannerConfig config_;
  ServiceContext& ctx_;
  PlannerPort& port_;
  PlannerOptions options_;
  Tenants<Tenant> tenants_;
  std::shared_ptr<const planning::LikelihoodProvider> likelihood_;   // the newest
  std::shared_ptr<const planning::StepSuccessModel> step_model_;     // the newest policy's, null without
  std::shared_ptr<llm::ChatClient> llm_;                             // likelihood or program_planner llm
  std::shared_ptr<planning::LlmLikelihood::Shared> llm_likelihood_;  // likelihood llm: answers across policies
  uint32_t policy_version_ = 0;
  PolicyVersions policy_versions_;  // the newest adopted from each trainer writer
};

}  // namespace mnemo::planner
