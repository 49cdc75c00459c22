#include "planner_node.h"

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "llm_planner.h"
#include "planning/llm_likelihood.h"
#include "mnemo/records/likelihood.pb.h"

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
  tasks_.reset();
  results_.reset();
  policy_.reset();
}

bool PlannerNode::Init(std::string* error) {
  options_ = PlannerOptionsFrom(config_);
  StartingPolicy start;
  if (!StartingPolicyFrom(config_, &start, error)) return false;
  likelihood_ = start.likelihood;
  if (start.model) {
    if (!TakeStepModel(*start.model, error)) {
      *error = config_.likelihood_file() + ": " + *error;
      return false;
    }
    if (step_model_) rt_.log().info("step-success model from {}: {} steps, {} pairs", config_.likelihood_file(), step_model_->examples(), step_model_->pairs());
  }
  if (config_.likelihood() == "llm" || config_.program_planner() == "llm") {
    llm::ClientOptions o;
    if (!llm::OptionsFromConfig(config_.llm(), &o, error)) return false;
    llm_ = llm::ChatClient::Create(o, error);
    if (!llm_) return false;
    rt_.log().info("model server {} ({}){}", o.endpoint, o.model, o.cache_file.empty() ? "" : ", response cache " + o.cache_file);
  }
  if (config_.likelihood() == "llm") {
    llm_likelihood_ = planning::LlmLikelihood::MakeShared(llm_, {config_.llm_logprobs(), 30.0});
    likelihood_ = std::make_shared<planning::LlmLikelihood>(llm_likelihood_, likelihood_);
  }
  auto& p = rt_.participant();
  using namespace dds::topics;
  actions_ = dds::Writer<msg::ActionPubSubType>::Create(p, kActions, error);
  status_ = dds::Writer<msg::TaskStatusPubSubType>::Create(p, kTaskStatus, error);
  if (!actions_ || !status_) return false;
  // The robot's map is its camera_source's, its memory state its memory's: only the owner of a
  // robot's state may change it.
  maps_ = rt_.SubscribeWithMeta<msg::StaticMapPubSubType>(kStaticMap, [this](const auto& m, const dds::SampleMeta& meta) {
    if (rt_.Owns(map_owners_, map_reader_, kStaticMap.name, m.robot_id(), meta.writer)) Push({Input::kMap, m});
  }, error);
  map_reader_ = maps_.get();
  memory_ = rt_.SubscribeWithMeta<msg::MemoryStatePubSubType>(kMemoryState, [this](const auto& m, const dds::SampleMeta& meta) {
    Input in{Input::kMemory};
    if (!rt_.Owns(memory_owners_, memory_reader_, kMemoryState.name, m.robot_id(), meta.writer, &in.new_owner)) return;
    rt_.counters().Add("memory_states");
    in.memory = m;
    Push(std::move(in));
  }, error);
  memory_reader_ = memory_.get();
  robots_ = rt_.Subscribe<msg::RobotStatePubSubType>(kRobotState, [this](const auto& r) {
    Input in{Input::kRobot};
    in.robot = r;
    Push(std::move(in));
  }, error);
  tasks_ = rt_.Subscribe<msg::TaskPubSubType>(kTasks, [this](const auto& t) {
    Input in{Input::kTask};
    in.task = t;
    Push(std::move(in));
  }, error);
  results_ = rt_.Subscribe<msg::ActionResultPubSubType>(kActionResults, [this](const auto& r) {
    Input in{Input::kResult};
    in.result = r;
    Push(std::move(in));
  }, error);
  if (config_.demonstrator()) {
    rt_.log().warn("demonstrator: searches by the privileged {} (for demonstrations, never for evaluation)", kGroundTruth.name);
    truth_ = rt_.Subscribe<msg::GroundTruthPubSubType>(kGroundTruth, [this](const auto& g) {
      Input in{Input::kTruth};
      in.truth = g;
      Push(std::move(in));
    }, error);
    if (!truth_) return false;
  }
  if (config_.likelihood() == "learned" || config_.likelihood() == "llm") {
    policy_ = rt_.SubscribeWithMeta<msg::PolicyUpdatePubSubType>(kPolicy, [this](const auto& u, const dds::SampleMeta& meta) {
      Input in{Input::kPolicy};
      in.policy = u;
      in.writer = meta.writer;
      Push(std::move(in));
    }, error);
    if (!policy_) return false;
  }
  return maps_ && memory_ && robots_ && tasks_ && results_;
}

PlannerNode::Tenant* PlannerNode::TenantFor(const std::string& robot) {
  auto it = tenants_.find(robot);
  if (it != tenants_.end()) return &it->second;
  if (!served_.Serves(robot)) {
    rt_.counters().Add("other_robots_skipped");  // another worker's robot: its own memory/planner serve it
    return nullptr;
  }
  if (tenants_.size() >= static_cast<size_t>(config_.max_robots())) {
    rt_.Reject("robots_refused", "robot " + robot, "already serving max_robots=" + std::to_string(config_.max_robots()));
    return nullptr;
  }
  return &tenants_[robot];
}

void PlannerNode::Push(Input in) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(std::move(in));
  }
  cv_.notify_one();
}

void PlannerNode::Reject(const std::string& what, const std::string& why) { rt_.Reject("inputs_rejected", what, why); }

void PlannerNode::Status(const std::string& robot, const Tenant& t, msg::TaskState state, const std::string& message) {
  msg::TaskStatus s;
  s.robot_id(robot);
  s.episode_id(t.episode);
  s.task_id(t.task ? t.task->task_id() : "");
  s.state(state);
  s.planning_cycles(t.planner ? t.planner->steps() : 0);
  s.message(message);
  s.stamp(dds::NowTime());
  status_->Write(s);
}

void PlannerNode::MaybeStartPending(const std::string& robot, Tenant& t) {
  if (!t.pending || !t.static_map) return;
  const std::string& ep = t.pending->episode_id();
  if (!ep.empty() && (ep != t.episode || ep != t.robot_episode)) return;
  if (policy_ && t.pending->min_policy_version() > policy_version_) {
    // Handed out after a policy this planner has not heard yet: wait for it, a bounded time.
    const auto waited = std::chrono::steady_clock::now() - t.pending_since;
    if (waited < std::chrono::duration<double>(config_.policy_wait_s())) return;
    rt_.counters().Add("stale_policy_starts");
    rt_.log().warn("{}: task {} was for policy version {} or newer; starting on version {} after {} s", robot,
                   t.pending->task_id(), t.pending->min_policy_version(), policy_version_, config_.policy_wait_s());
  }
  const msg::Task task = *t.pending;
  t.pending.reset();
  StartTask(robot, t, task);
}

bool PlannerNode::BuildMap(Tenant& t) {
  const auto& m = *t.static_map;
  const auto& g = m.grid();
  geometry::OccupancyGrid grid(Eigen::Vector2d(g.origin().x(), g.origin().y()), g.resolution_m(), g.width(), g.height());
  for (uint32_t i = 0; i < g.height(); ++i) {
    for (uint32_t j = 0; j < g.width(); ++j) grid.Set(i, j, g.cells()[i * g.width() + j] != 0);
  }
  std::map<std::string, std::string> room_type;
  for (const auto& r : m.rooms()) room_type[r.id()] = dds::RoomTypeName(r.type());
  std::vector<planning::ReceptacleInfo> rec;
  for (const auto& f : m.furniture()) {
    const Eigen::Vector3d c = dds::FromMsg(f.center()), s = dds::FromMsg(f.size());
    rec.push_back({f.id(), f.type(), room_type[f.room_id()], Eigen::AlignedBox3d(c - s / 2, c + s / 2), f.openable()});
  }
  // Reachability is judged from where the robot is now: a map built before its pose is known
  // would call everything unreachable.
  t.map = std::make_unique<planning::ReceptacleMap>(grid, rec, t.robot_xy);
  for (int i = 0; i < t.map->size(); ++i) {
    if (t.map->reachable(i)) return true;
  }
  return false;
}

void PlannerNode::StartTask(const std::string& robot, Tenant& t, const msg::Task& task) {
  if (!BuildMap(t)) {
    Reject("task " + task.task_id(), "no receptacle is reachable from the robot's position");
    return;
  }
  std::vector<Goal> goals;
  for (const auto& g : task.goals()) {
    if (g.predicate() != "on" && g.predicate() != "within" && g.predicate() != "found") {
      Reject("task " + task.task_id(), "goal predicate '" + g.predicate() + "' is not supported (on, within, found)");
      return;
    }
    goals.push_back({g.predicate(), g.subject(), g.target(), g.all()});
  }
  if (goals.empty()) {
    Reject("task " + task.task_id(), "no goals");
    return;
  }
  t.task = task;
  t.likelihood = likelihood_;  // a newer policy applies from the next episode on
  t.step_model = step_model_;
  t.policy_version = policy_version_;
  if (config_.program_planner() == "llm") {
    std::map<std::string, std::string> room_type;
    for (const auto& r : t.static_map->rooms()) room_type[r.id()] = dds::RoomTypeName(r.type());
    std::vector<planning::PromptFurniture> house;
    for (const auto& f : t.static_map->furniture()) house.push_back({f.id(), f.room_id(), room_type[f.room_id()]});
    LlmPlannerOptions lo;
    lo.max_steps = options_.max_steps;
    lo.max_consecutive_failures = options_.max_consecutive_failures;
    t.planner = std::make_unique<LlmPlanner>(*t.map, std::move(house), llm_, task.instruction(), lo);
    t.llm_seen = {};
  } else {
    auto planner = std::make_unique<TaskPlanner>(*t.map, *t.likelihood, options_);
    if (t.step_model) planner->SetStepModel(t.step_model.get());
    t.planner = std::move(planner);
  }
  t.planner->Reset(goals);
  t.step_index = 0;
  t.action_id.clear();
  rt_.counters().Add("tasks");
  rt_.log().info("{}: task {}: {} (policy version {})", robot, task.task_id(), task.instruction(), policy_version_);
  Status(robot, t, msg::TASK_RUNNING, task.instruction());
  // The first step waits for the memory to have consumed the episode's first view.
  WaitThenPlan(robot, t, {t.episode, t.robot ? t.robot->last_frame_seq : 0, "", t.robot ? t.robot->sim_steps : 0});
}

void PlannerNode::WaitThenPlan(const std::string& robot, Tenant& t, StepGate::Expect expect) {
  // The demonstrator's oracle must be of the same state as the memory, or which step it takes
  // would depend on which topic's sample came first.
  expect.truth = config_.demonstrator();
  t.gate.Arm(expect, std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(static_cast<int64_t>(config_.memory_wait_s() * 1000)));
  PlanIfReady(robot, t);
}

void PlannerNode::PlanIfReady(const std::string& robot, Tenant& t) {
  std::optional<MemoryProgress> mem;
  if (t.memory) mem = MemoryProgress{t.memory->episode_id(), t.memory->frame_seq(), t.memory->last_action_id()};
  const TruthProgress* truth = t.truth_progress ? &*t.truth_progress : nullptr;
  const auto verdict = t.gate.Check(mem ? &*mem : nullptr, t.robot ? &*t.robot : nullptr, truth, std::chrono::steady_clock::now());
  if (verdict == StepGate::Verdict::kTimedOut) {
    rt_.counters().Add("memory_wait_timeouts");
    rt_.log().warn("{}: planning without {} after {} s", robot, t.gate.Missing(mem ? &*mem : nullptr, t.robot ? &*t.robot : nullptr, truth),
                   config_.memory_wait_s());
  }
  if ((verdict == StepGate::Verdict::kReady || verdict == StepGate::Verdict::kTimedOut) && t.planner && t.task) {
    PlanNext(robot, t);
  }
}

void PlannerNode::PlanNext(const std::string& robot, Tenant& t) {
  MemoryView view;
  if (t.memory) {
    for (const auto& e : t.memory->entities()) {
      // The memory writes only the enum's names; any other word says nothing of the entity.
      const EntityState state = ParseEntityState(e.state()).value_or(EntityState::kNone);
      if (e.is_static()) {
        if (state == EntityState::kOpen || state == EntityState::kClosed) view.open[e.name()] = state == EntityState::kOpen;
        continue;
      }
      KnownObject o{e.name(), e.category(), dds::FromMsg(e.centroid()), state, "", "", static_cast<int>(e.observations()),
                    e.confidence()};
      if (!e.relations().empty()) {
        o.relation = e.relations()[0].predicate();
        o.target = e.relations()[0].target();
      }
      view.objects.push_back(o);
    }
  }
  if (auto* tp = dynamic_cast<TaskPlanner*>(t.planner.get()); tp && config_.demonstrator()) {
    std::map<std::string, std::vector<int>> truth;
    for (const auto& [type, holders] : t.truth)
      for (const auto& id : holders)
        if (const int r = t.map->Find(id); r >= 0) truth[type].push_back(r);
    tp->SetOracleTruth(std::move(truth));
  }
  const auto t0 = std::chrono::steady_clock::now();
  t.step = t.planner->Next(view, t.robot_xy);
  rt_.counters().Add("decision_us", std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count());
  ExportModelCounters(t);
  if (t.step.kind == StepKind::kVerify) rt_.counters().Add("step_model_verifies");
  if (t.step.given_up > 0) rt_.counters().Add("step_model_retries_given_up", t.step.given_up);
  msg::Action a;
  a.robot_id(robot);
  a.episode_id(t.episode);
  a.task_id(t.task->task_id());
  a.action_id(t.task->task_id() + "/" + std::to_string(t.step_index));
  a.step_index(t.step_index++);
  a.program(planning::FormatCalls(t.step.calls));
  a.policy_version(t.policy_version);  // the one the episode runs, not the newest heard
  a.planned_distance_m(t.step.planned_distance_m);
  for (const auto& c : t.step.calls) {
    msg::SkillCall sc;
    if (!dds::ParseSkill(c.name, &sc.skill())) continue;
    sc.args(c.args);
    if (c.target_position) {
      sc.has_target_position(true);
      sc.target_position(dds::ToMsg(*c.target_position));
    }
    a.calls().push_back(sc);
  }
  for (const auto& p : t.step.target) {
    msg::GoalPredicate g;
    g.predicate(p.name);
    g.subject(p.args.empty() ? "" : p.args[0]);
    g.target(p.args.size() > 1 ? p.args[1] : "");
    if (p.name == "at") {  // at(receptacle): unary on the target
      g.target(g.subject());
      g.subject("");
    }
    a.target_state().push_back(g);
  }
  t.action_id = a.action_id();
  rt_.counters().Add("steps");
  rt_.log().debug("{}: {}", robot, a.program());
  actions_->Write(a);
}

bool PlannerNode::TakeStepModel(const records::LikelihoodModel& model, std::string* error) {
  if (!config_.step_model() || !model.has_step_success()) {
    step_model_.reset();
    return true;
  }
  auto m = std::make_shared<planning::StepSuccessModel>();
  if (!m->FromProto(model.step_success(), error)) return false;
  step_model_ = std::move(m);
  return true;
}

void PlannerNode::ExportModelCounters(Tenant& t) {
  if (!llm_) return;
  llm::ExportStats(llm_->stats(), "llm_", &rt_.counters());
  if (llm_likelihood_) {
    rt_.counters().Get("llm_likelihood_asked") = llm_likelihood_->asked.load();
    rt_.counters().Get("llm_likelihood_fallbacks") = llm_likelihood_->fallbacks.load();
    rt_.counters().Get("llm_likelihood_unparsable") = llm_likelihood_->unparsable.load();
  }
  if (const auto* p = dynamic_cast<const LlmPlanner*>(t.planner.get())) {
    // Per task; the totals over tasks are the sums of what each planner added since the last look.
    const LlmPlannerCounts& c = p->counts();
    LlmPlannerCounts& seen = t.llm_seen;
    rt_.counters().Add("llm_planner_steps", c.steps - seen.steps);
    rt_.counters().Add("llm_planner_reprompts", c.reprompts - seen.reprompts);
    rt_.counters().Add("llm_planner_rejected_steps", c.rejected_steps - seen.rejected_steps);
    rt_.counters().Add("llm_planner_endpoint_failures", c.endpoint_failures - seen.endpoint_failures);
    if (c.rejected_steps > seen.rejected_steps) rt_.log().warn("model program rejected: {}", p->last_reason());
    seen = c;
  }
}

void PlannerNode::Handle(Input& in) {
  switch (in.kind) {
    case Input::kMap: return OnMap(in);
    case Input::kRobot: return OnRobot(in);
    case Input::kMemory: return OnMemory(in);
    case Input::kTask: return OnTask(in);
    case Input::kResult: return OnResult(in);
    case Input::kTruth: return OnTruth(in);
    case Input::kPolicy: return OnPolicy(in);
  }
}

void PlannerNode::OnMap(const Input& in) {
  Tenant* tp = TenantFor(in.map.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  if (t.static_map && t.episode == in.map.episode_id()) return;
  const auto& g = in.map.grid();
  if (g.cells().size() != size_t(g.width()) * g.height() || !(g.resolution_m() > 0)) {
    Reject("static map of " + in.map.robot_id(), "grid size does not match its cells");
    return;
  }
  t.static_map = in.map;
  t.map.reset();
  t.episode = in.map.episode_id();
  t.truth.clear();
  t.truth_progress.reset();
  t.memory.reset();
  if (t.next_memory && t.next_memory->episode_id() == t.episode) t.memory = t.next_memory;
  t.next_memory.reset();
  t.task.reset();
  t.planner.reset();
  t.action_id.clear();
  t.gate.Disarm();
  MaybeStartPending(in.map.robot_id(), t);
}

void PlannerNode::OnRobot(const Input& in) {
  Tenant* tp = TenantFor(in.robot.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  const auto& p = in.robot.world_T_base().position();
  if (std::isfinite(p.x()) && std::isfinite(p.y())) {
    t.robot_xy = Eigen::Vector2d(p.x(), p.y());
    t.robot_episode = in.robot.episode_id();
    t.robot = RobotProgress{in.robot.episode_id(), in.robot.sim_steps(), in.robot.last_frame_seq()};
  }
  MaybeStartPending(in.robot.robot_id(), t);
  PlanIfReady(in.robot.robot_id(), t);
}

void PlannerNode::OnMemory(const Input& in) {
  Tenant* tp = TenantFor(in.memory.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  if (in.memory.episode_id() != t.episode) {
    // The memory's first state of a new episode can overtake the episode's map (it comes
    // camera -> memory -> planner, the map camera -> planner): it is kept for the map, not
    // dropped, or the first step would wait out memory_wait_s for a state that never comes
    // again (the camera renders nothing more until that step).
    t.next_memory = in.memory;
    return;
  }
  // Versions move only forward from the owner; a new owner (a restarted memory) starts again.
  if (in.new_owner) t.memory.reset();
  if (t.memory && in.memory.version() < t.memory->version() && in.memory.frame_seq() < t.memory->frame_seq()) return;
  t.memory = in.memory;
  PlanIfReady(in.memory.robot_id(), t);
}

void PlannerNode::OnTask(const Input& in) {
  Tenant* tp = TenantFor(in.task.robot_id());
  if (!tp) return;
  Tenant& t = *tp;
  // The current task is transient-local: a task already taken up may be seen again (a
  // reconnect); it is not restarted.
  if (t.task && t.task->task_id() == in.task.task_id() && t.task->episode_id() == in.task.episode_id()) return;
  t.pending = in.task;  // starts once its episode's map, robot pose and policy are in (maybe now)
  t.pending_since = std::chrono::steady_clock::now();
  MaybeStartPending(in.task.robot_id(), t);
}

void PlannerNode::OnResult(const Input& in) {
  auto it = tenants_.find(in.result.robot_id());
  // Only the result of the step in flight (an empty id never matches: nothing is in flight).
  if (it == tenants_.end() || it->second.action_id.empty() || !it->second.planner ||
      in.result.action_id() != it->second.action_id) {
    return;
  }
  Tenant& t = it->second;
  const auto& r = in.result;
  t.action_id.clear();
  t.planner->OnResult(t.step, r.success(), dds::FromMsg(r.cause()), r.failure_reason());
  if (t.step.kind == StepKind::kDone || t.planner->done()) {
    const bool ok = t.planner->believes_goals_hold();
    // What the planner believes from its memory; the judge's TaskFeedback is the verdict.
    Status(r.robot_id(), t, ok ? msg::TASK_SUCCEEDED : msg::TASK_FAILED,
           (ok ? "believes " : "gave up: ") + t.planner->last_reason());
    rt_.log().info("{}: task {} ended: {}", r.robot_id(), t.task->task_id(), t.planner->last_reason());
    if (t.step.kind != StepKind::kDone) PlanNext(r.robot_id(), t);  // the planner's Done step
    else t.task.reset();
    return;
  }
  WaitThenPlan(r.robot_id(), t, {t.episode, r.last_frame_seq(), r.action_id(), r.sim_steps()});
}

void PlannerNode::OnTruth(const Input& in) {
  Tenant* tp = TenantFor(in.truth.robot_id());
  if (!tp || in.truth.episode_id() != tp->episode) return;
  tp->truth.clear();
  for (const auto& o : in.truth.objects()) tp->truth[o.type()].push_back(o.parent_id());
  tp->truth_progress = TruthProgress{in.truth.episode_id(), in.truth.frame_seq()};
}

void PlannerNode::OnPolicy(const Input& in) {
  if (in.policy.model() != "likelihood" || in.policy.format() != "mnemo.records.LikelihoodModel") return;
  if (auto it = policy_version_by_writer_.find(in.writer); it != policy_version_by_writer_.end()) {
    if (in.policy.version() == it->second) return;  // seen again (transient-local, a reconnect)
    if (in.policy.version() < it->second) {
      Reject("policy update v" + std::to_string(in.policy.version()),
             "older than v" + std::to_string(it->second) + " from the same trainer (a replay)");
      return;
    }
  }
  records::LikelihoodModel model;
  auto learned = std::make_shared<planning::LearnedLikelihood>();
  std::string error;
  if (!model.ParseFromArray(in.policy.payload().data(), static_cast<int>(in.policy.payload().size())) ||
      !learned->FromProto(model, &error)) {
    Reject("policy update v" + std::to_string(in.policy.version()), error.empty() ? "payload does not parse" : error);
    return;
  }
  if (!TakeStepModel(model, &error)) {
    Reject("policy update v" + std::to_string(in.policy.version()), error);
    return;
  }
  likelihood_ = learned;
  if (llm_likelihood_) likelihood_ = std::make_shared<planning::LlmLikelihood>(llm_likelihood_, learned);
  policy_version_ = in.policy.version();
  policy_version_by_writer_[in.writer] = policy_version_;
  if (policy_version_by_writer_.size() > 64) {
    // Bounded against a flood of writers; never the entry of the trainer just adopted.
    auto victim = policy_version_by_writer_.begin();
    if (victim->first == in.writer) ++victim;
    policy_version_by_writer_.erase(victim);
  }
  rt_.counters().Get("policy_version") = policy_version_;
  for (auto& [robot, t] : tenants_) MaybeStartPending(robot, t);  // a task that waited for it
  rt_.log().info("policy version {} ({} counts, step model {}) from the next episode on", policy_version_, learned->size(),
                 step_model_ ? "from " + std::to_string(step_model_->examples()) + " steps" : std::string("none"));
}

int PlannerNode::Run() {
  rt_.AnnounceReady();
  while (!ShutdownRequested()) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return !queue_.empty(); });
    std::deque<Input> batch;
    batch.swap(queue_);
    lock.unlock();
    for (auto& in : batch) {
      try {
        Handle(in);
      } catch (const std::exception& e) {
        Reject("input", e.what());
      }
    }
    // A memory that never catches up (none running, a lost sample): plan on what there is. A
    // task whose policy never comes starts on the one there is.
    for (auto& [robot, t] : tenants_) {
      if (t.gate.armed()) PlanIfReady(robot, t);
      if (t.pending) MaybeStartPending(robot, t);
    }
  }
  return kExitOk;
}

}  // namespace mnemo::planner
