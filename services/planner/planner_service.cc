#include "planner_service.h"

#include <cmath>

#include "dds/convert.h"
#include "dds/skills.h"
#include "planner_config.h"
#include "planner_msg.h"

namespace mnemo::planner {

std::unique_ptr<PlannerService> PlannerService::Create(const config::PlannerConfig& config, ServiceContext& ctx,
                                                       PlannerPort& port, std::string* error) {
  std::unique_ptr<PlannerService> s(new PlannerService(config, ctx, port));
  if (!s->Init(error)) return nullptr;
  return s;
}

PlannerService::PlannerService(const config::PlannerConfig& c, ServiceContext& ctx, PlannerPort& port)
    : config_(c), ctx_(ctx), port_(port), options_(PlannerOptionsFrom(c)), tenants_(c.robots(), c.max_robots()) {
  // A robot never given a task (a ghost map, a robot state with no task behind it) may make room;
  // one between its tasks keeps its map for the next.
  tenants_.EvictWhen([](const Tenant& t) { return !t.ever_tasked; });
}

bool PlannerService::follows_policy() const { return config_.likelihood() == "learned" || config_.likelihood() == "llm"; }

bool PlannerService::Init(std::string* error) {
  StartingPolicy start;
  if (!StartingPolicyFrom(config_, &start, error)) return false;
  likelihood_ = start.likelihood;
  if (start.model) {
    if (!TakeStepModel(*start.model, error)) {
      *error = config_.likelihood_file() + ": " + *error;
      return false;
    }
    if (step_model_) {
      ctx_.log().info("step-success model from {}: {} steps, {} pairs", config_.likelihood_file(), step_model_->examples(),
                      step_model_->pairs());
    }
  }
  if (config_.likelihood() == "llm" || config_.program_planner() == "llm") {
    llm::ClientOptions o;
    if (!llm::OptionsFromConfig(config_.llm(), &o, error)) return false;
    llm_ = llm::ChatClient::Create(o, error);
    if (!llm_) return false;
    ctx_.log().info("model server {} ({}){}", o.endpoint, o.model, o.cache_file.empty() ? "" : ", response cache " + o.cache_file);
  }
  if (config_.likelihood() == "llm") {
    llm_likelihood_ = planning::LlmLikelihood::MakeShared(llm_, {config_.llm_logprobs(), 30.0});
    likelihood_ = std::make_shared<planning::LlmLikelihood>(llm_likelihood_, likelihood_);
  }
  return true;
}

void PlannerService::Status(const std::string& robot, const Tenant& t, msg::TaskState state, const std::string& message) {
  msg::TaskStatus s;
  s.robot_id(robot);
  s.episode_id(t.episode);
  s.task_id(t.task ? t.task->task_id() : "");
  s.state(state);
  s.planning_cycles(t.planner ? t.planner->steps() : 0);
  s.message(message);
  s.stamp(dds::NowTime());
  port_.PublishStatus(s);
}

void PlannerService::MaybeStartPending(const std::string& robot, Tenant& t) {
  if (!t.pending || !t.static_map) return;
  const std::string& ep = t.pending->episode_id();
  if (!ep.empty() && (ep != t.episode || ep != t.robot_episode)) return;
  if (follows_policy() && t.pending->min_policy_version() > policy_version_) {
    // Handed out after a policy this planner has not heard yet: wait for it, a bounded time.
    const auto waited = std::chrono::steady_clock::now() - t.pending_since;
    if (waited < std::chrono::duration<double>(config_.policy_wait_s())) return;
    ctx_.counters().Add("stale_policy_starts");
    ctx_.log().warn("{}: task {} was for policy version {} or newer; starting on version {} after {} s", robot,
                    t.pending->task_id(), t.pending->min_policy_version(), policy_version_, config_.policy_wait_s());
  }
  const msg::Task task = *t.pending;
  t.pending.reset();
  StartTask(robot, t, task);
}

void PlannerService::StartTask(const std::string& robot, Tenant& t, const msg::Task& task) {
  // Reachability is judged from where the robot is now: a map built before its pose is known
  // would call everything unreachable.
  t.map = ReceptacleMapOf(*t.static_map, t.robot_xy);
  bool reachable = false;
  for (int i = 0; i < t.map->size() && !reachable; ++i) reachable = t.map->reachable(i);
  if (!reachable) {
    Reject("task " + task.task_id(), "no receptacle is reachable from the robot's position");
    return;
  }
  std::vector<Goal> goals;
  if (std::string why; !GoalsOf(task, &goals, &why)) {
    Reject("task " + task.task_id(), why);
    return;
  }
  t.task = task;
  t.likelihood = likelihood_;  // a newer policy applies from the next episode on
  t.step_model = step_model_;
  t.policy_version = policy_version_;
  if (config_.program_planner() == "llm") {
    LlmPlannerOptions lo;
    lo.max_steps = options_.max_steps;
    lo.max_consecutive_failures = options_.max_consecutive_failures;
    t.planner = std::make_unique<LlmPlanner>(*t.map, PromptHouseOf(*t.static_map), llm_, task.instruction(), lo);
    t.llm_seen = {};
  } else {
    auto planner = std::make_unique<TaskPlanner>(*t.map, *t.likelihood, options_);
    if (t.step_model) planner->SetStepModel(t.step_model.get());
    t.planner = std::move(planner);
  }
  t.planner->Reset(goals);
  t.step_index = 0;
  t.action_id.clear();
  ctx_.counters().Add("tasks");
  ctx_.log().info("{}: task {}: {} (policy version {})", robot, task.task_id(), task.instruction(), policy_version_);
  Status(robot, t, msg::TASK_RUNNING, task.instruction());
  // The first step waits for the memory to have consumed the episode's first view.
  WaitThenPlan(robot, t, {t.episode, t.robot ? t.robot->last_frame_seq : 0, "", t.robot ? t.robot->sim_steps : 0});
}

void PlannerService::WaitThenPlan(const std::string& robot, Tenant& t, StepGate::Expect expect) {
  // The demonstrator's oracle must be of the same state as the memory, or which step it takes
  // would depend on which topic's sample came first.
  expect.truth = config_.demonstrator();
  t.gate.Arm(expect, std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(static_cast<int64_t>(config_.memory_wait_s() * 1000)));
  PlanIfReady(robot, t);
}

void PlannerService::PlanIfReady(const std::string& robot, Tenant& t) {
  std::optional<MemoryProgress> mem;
  if (t.memory) mem = ProgressOf(*t.memory);
  const TruthProgress* truth = t.truth_progress ? &*t.truth_progress : nullptr;
  const RobotProgress* robot_progress = t.robot ? &*t.robot : nullptr;
  const auto verdict = t.gate.Check(mem ? &*mem : nullptr, robot_progress, truth, std::chrono::steady_clock::now());
  if (verdict == StepGate::Verdict::kTimedOut) {
    ctx_.counters().Add("memory_wait_timeouts");
    ctx_.log().warn("{}: planning without {} after {} s", robot, t.gate.Missing(mem ? &*mem : nullptr, robot_progress, truth),
                    config_.memory_wait_s());
  }
  if ((verdict == StepGate::Verdict::kReady || verdict == StepGate::Verdict::kTimedOut) && t.planner && t.task) {
    PlanNext(robot, t);
  }
}

void PlannerService::PlanNext(const std::string& robot, Tenant& t) {
  const MemoryView view = t.memory ? MemoryViewOf(*t.memory) : MemoryView{};
  if (auto* tp = dynamic_cast<TaskPlanner*>(t.planner.get()); tp && config_.demonstrator()) {
    std::map<std::string, std::vector<int>> truth;
    for (const auto& [type, holders] : t.truth)
      for (const auto& id : holders)
        if (const int r = t.map->Find(id); r >= 0) truth[type].push_back(r);
    tp->SetOracleTruth(std::move(truth));
  }
  const auto t0 = std::chrono::steady_clock::now();
  t.step = t.planner->Next(view, t.robot_xy);
  ctx_.counters().Add("decision_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  ExportModelCounters(t);
  if (t.step.kind == StepKind::kVerify) ctx_.counters().Add("step_model_verifies");
  if (t.step.given_up > 0) ctx_.counters().Add("step_model_retries_given_up", t.step.given_up);
  // The episode's policy version, not the newest heard.
  const msg::Action a = ActionOf(t.step, *t.task, robot, t.episode, t.step_index++, t.policy_version);
  t.action_id = a.action_id();
  ctx_.counters().Add("steps");
  ctx_.log().debug("{}: {}", robot, a.program());
  port_.PublishAction(a);
}

bool PlannerService::TakeStepModel(const records::LikelihoodModel& model, std::string* error) {
  if (!config_.step_model() || !model.has_step_success()) {
    step_model_.reset();
    return true;
  }
  auto m = std::make_shared<planning::StepSuccessModel>();
  if (!m->FromProto(model.step_success(), error)) return false;
  step_model_ = std::move(m);
  return true;
}

void PlannerService::ExportModelCounters(Tenant& t) {
  if (!llm_) return;
  llm::ExportStats(llm_->stats(), "llm_", &ctx_.counters());
  if (llm_likelihood_) {
    ctx_.counters().Get("llm_likelihood_asked") = llm_likelihood_->asked.load();
    ctx_.counters().Get("llm_likelihood_fallbacks") = llm_likelihood_->fallbacks.load();
    ctx_.counters().Get("llm_likelihood_unparsable") = llm_likelihood_->unparsable.load();
  }
  if (const auto* p = dynamic_cast<const LlmPlanner*>(t.planner.get())) {
    // Per task; the totals over tasks are the sums of what each planner added since the last look.
    const LlmPlannerCounts& c = p->counts();
    LlmPlannerCounts& seen = t.llm_seen;
    ctx_.counters().Add("llm_planner_steps", c.steps - seen.steps);
    ctx_.counters().Add("llm_planner_reprompts", c.reprompts - seen.reprompts);
    ctx_.counters().Add("llm_planner_rejected_steps", c.rejected_steps - seen.rejected_steps);
    ctx_.counters().Add("llm_planner_endpoint_failures", c.endpoint_failures - seen.endpoint_failures);
    if (c.rejected_steps > seen.rejected_steps) ctx_.log().warn("model program rejected: {}", p->last_reason());
    seen = c;
  }
}

void PlannerService::OnMap(const msg::StaticMap& m) {
  Tenant* tp = tenants_.Get(m.robot_id(), ctx_);
  if (!tp) return;
  Tenant& t = *tp;
  if (t.static_map && t.episode == m.episode_id()) return;
  if (std::string why; !CheckStaticMap(m, &why)) {
    Reject("static map of " + m.robot_id(), why);
    return;
  }
  t.static_map = m;
  t.map.reset();
  t.episode = m.episode_id();
  t.truth.clear();
  t.truth_progress.reset();
  t.memory.reset();
  if (t.next_memory && t.next_memory->episode_id() == t.episode) t.memory = t.next_memory;
  t.next_memory.reset();
  t.task.reset();
  t.planner.reset();
  t.action_id.clear();
  t.gate.Disarm();
  MaybeStartPending(m.robot_id(), t);
}

void PlannerService::OnRobot(const msg::RobotState& r) {
  Tenant* tp = tenants_.Get(r.robot_id(), ctx_);
  if (!tp) return;
  Tenant& t = *tp;
  const auto& p = r.world_T_base().position();
  if (std::isfinite(p.x()) && std::isfinite(p.y())) {
    t.robot_xy = Eigen::Vector2d(p.x(), p.y());
    t.robot_episode = r.episode_id();
    t.robot = RobotProgress{r.episode_id(), r.sim_steps(), r.last_frame_seq()};
  }
  MaybeStartPending(r.robot_id(), t);
  PlanIfReady(r.robot_id(), t);
}

void PlannerService::OnMemory(const msg::MemoryState& m, bool new_owner) {
  Tenant* tp = tenants_.Get(m.robot_id(), ctx_);
  if (!tp) return;
  Tenant& t = *tp;
  if (m.episode_id() != t.episode) {
    // The memory's first state of a new episode can overtake the episode's map (it comes
    // camera -> memory -> planner, the map camera -> planner): it is kept for the map, not
    // dropped, or the first step would wait out memory_wait_s for a state that never comes
    // again (the camera renders nothing more until that step).
    t.next_memory = m;
    return;
  }
  // Versions move only forward from the owner; a new owner (a restarted memory) starts again.
  if (new_owner) t.memory.reset();
  if (t.memory && m.version() < t.memory->version() && m.frame_seq() < t.memory->frame_seq()) return;
  t.memory = m;
  PlanIfReady(m.robot_id(), t);
}

void PlannerService::OnTask(const msg::Task& task) {
  Tenant* tp = tenants_.Get(task.robot_id(), ctx_);
  if (!tp) return;
  Tenant& t = *tp;
  // The current task is transient-local: a task already taken up may be seen again (a
  // reconnect); it is not restarted.
  if (t.task && t.task->task_id() == task.task_id() && t.task->episode_id() == task.episode_id()) return;
  t.ever_tasked = true;
  t.pending = task;  // starts once its episode's map, robot pose and policy are in (maybe now)
  t.pending_since = std::chrono::steady_clock::now();
  MaybeStartPending(task.robot_id(), t);
}

void PlannerService::OnResult(const msg::ActionResult& r) {
  Tenant* tp = tenants_.Find(r.robot_id());
  // Only the result of the step in flight (an empty id never matches: nothing is in flight).
  if (!tp || tp->action_id.empty() || !tp->planner || r.action_id() != tp->action_id) return;
  Tenant& t = *tp;
  t.action_id.clear();
  t.planner->OnResult(t.step, r.success(), dds::FromMsg(r.cause()), r.failure_reason());
  if (t.step.kind == StepKind::kDone || t.planner->done()) {
    const bool ok = t.planner->believes_goals_hold();
    // What the planner believes from its memory; the judge's TaskFeedback is the verdict.
    Status(r.robot_id(), t, ok ? msg::TASK_SUCCEEDED : msg::TASK_FAILED, (ok ? "believes " : "gave up: ") + t.planner->last_reason());
    ctx_.log().info("{}: task {} ended: {}", r.robot_id(), t.task->task_id(), t.planner->last_reason());
    if (t.step.kind != StepKind::kDone) PlanNext(r.robot_id(), t);  // the planner's Done step
    else t.task.reset();
    return;
  }
  WaitThenPlan(r.robot_id(), t, {t.episode, r.last_frame_seq(), r.action_id(), r.sim_steps()});
}

void PlannerService::OnTruth(const msg::GroundTruth& g) {
  Tenant* tp = tenants_.Get(g.robot_id(), ctx_);
  if (!tp || g.episode_id() != tp->episode) return;
  tp->truth.clear();
  for (const auto& o : g.objects()) tp->truth[o.type()].push_back(o.parent_id());
  tp->truth_progress = TruthProgress{g.episode_id(), g.frame_seq()};
}

void PlannerService::OnPolicy(const msg::PolicyUpdate& u, const std::string& writer) {
  if (u.model() != "likelihood" || u.format() != "mnemo.records.LikelihoodModel") return;
  const std::string what = "policy update v" + std::to_string(u.version());
  std::string why;
  if (!policy_versions_.IsNew(writer, u.version(), &why)) {
    if (!why.empty()) Reject(what, why);
    return;
  }
  records::LikelihoodModel model;
  auto learned = std::make_shared<planning::LearnedLikelihood>();
  std::string error;
  if (!model.ParseFromArray(u.payload().data(), static_cast<int>(u.payload().size())) || !learned->FromProto(model, &error)) {
    Reject(what, error.empty() ? "payload does not parse" : error);
    return;
  }
  if (!TakeStepModel(model, &error)) {
    Reject(what, error);
    return;
  }
  likelihood_ = learned;
  if (llm_likelihood_) likelihood_ = std::make_shared<planning::LlmLikelihood>(llm_likelihood_, learned);
  policy_version_ = u.version();
  policy_versions_.Adopted(writer, policy_version_);
  ctx_.counters().Get("policy_version") = policy_version_;
  for (auto& [robot, t] : tenants_) MaybeStartPending(robot, t);  // a task that waited for it
  ctx_.log().info("policy version {} ({} counts, step model {}) from the next episode on", policy_version_, learned->size(),
                  step_model_ ? "from " + std::to_string(step_model_->examples()) + " steps" : std::string("none"));
}

void PlannerService::Tick() {
  // A memory that never catches up (none running, a lost sample): plan on what there is. A task
  // whose policy never comes starts on the one there is.
  for (auto& [robot, t] : tenants_) {
    if (t.gate.armed()) PlanIfReady(robot, t);
    if (t.pending) MaybeStartPending(robot, t);
  }
}

}  // namespace mnemo::planner
