#include "feedback_node.h"

#include <chrono>

#include "core/shutdown.h"
#include "dds/convert.h"
#include "dds/skills.h"
#include "dds/topics.h"

namespace mnemo::feedback {
namespace {

double UnixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

records::GoalRecord ToRecord(const msg::GoalPredicate& g) {
  records::GoalRecord r;
  r.set_predicate(g.predicate());
  r.set_subject(g.subject());
  r.set_target(g.target());
  r.set_all(g.all());
  return r;
}

msg::GoalPredicate ToMsg(const records::GoalRecord& r) {
  msg::GoalPredicate g;
  g.predicate(r.predicate());
  g.subject(r.subject());
  g.target(r.target());
  g.all(r.all());
  return g;
}

records::StepRecord ToRecord(const msg::Action& a) {
  records::StepRecord s;
  s.set_action_id(a.action_id());
  s.set_program(a.program());
  s.set_policy_version(a.policy_version());
  s.set_planned_distance_m(a.planned_distance_m());
  for (const auto& c : a.calls()) {
    auto* rc = s.add_calls();
    const char* name = dds::SkillName(c.skill());
    rc->set_skill(name ? name : "");
    for (const auto& arg : c.args()) rc->add_args(arg);
    rc->set_has_target_position(c.has_target_position());
    if (c.has_target_position()) {
      rc->set_target_x(c.target_position().x());
      rc->set_target_y(c.target_position().y());
      rc->set_target_z(c.target_position().z());
    }
  }
  for (const auto& g : a.target_state()) *s.add_target_state() = ToRecord(g);
  return s;
}

}  // namespace

msg::EpisodeRecord ToMsg(const records::EpisodeRecord& r) {
  msg::EpisodeRecord m;
  m.episode_id(r.episode_id());
  m.robot_id(r.robot_id());
  m.policy_version(r.policy_version());
  m.task().robot_id(r.robot_id());
  m.task().episode_id(r.episode_id());
  m.task().task_id(r.task_id());
  m.task().instruction(r.instruction());
  for (const auto& g : r.goals()) m.task().goals().push_back(ToMsg(g));
  for (const auto& s : r.steps()) {
    msg::StepNode n;
    n.node_id(s.node_id());
    n.parent_node_id(s.parent_node_id());
    auto& a = n.action();
    a.robot_id(r.robot_id());
    a.episode_id(r.episode_id());
    a.task_id(r.task_id());
    a.action_id(s.action_id());
    a.step_index(s.node_id());
    a.program(s.program());
    a.policy_version(s.policy_version());
    for (const auto& c : s.calls()) {
      msg::SkillCall sc;
      msg::Skill skill;
      if (dds::ParseSkill(c.skill(), &skill)) sc.skill(skill);
      for (const auto& arg : c.args()) sc.args().push_back(arg);
      sc.has_target_position(c.has_target_position());
      sc.target_position(dds::ToMsg(Eigen::Vector3d(c.target_x(), c.target_y(), c.target_z())));
      a.calls().push_back(sc);
    }
    for (const auto& g : s.target_state()) a.target_state().push_back(ToMsg(g));
    auto& res = n.result();
    res.robot_id(r.robot_id());
    res.episode_id(r.episode_id());
    res.action_id(s.action_id());
    res.success(s.executed());
    res.calls_executed(s.calls_executed());
    res.failure_reason(s.failure_reason());
    res.sim_steps(s.sim_steps());
    res.travel_m(s.travel_m());
    n.step_value(s.step_value());
    n.task_value(s.task_value());
    m.nodes().push_back(n);
  }
  auto& o = m.outcome();
  o.robot_id(r.robot_id());
  o.episode_id(r.episode_id());
  o.task_id(r.task_id());
  o.success(r.outcome().success());
  o.percent_complete(r.outcome().percent_complete());
  o.sim_steps(r.outcome().sim_steps());
  o.planning_cycles(r.outcome().planning_cycles());
  o.rearrangements(r.outcome().rearrangements());
  o.extraneous_actions(r.outcome().extraneous_actions());
  o.travel_m(r.outcome().travel_m());
  std::string bytes;
  r.SerializeToString(&bytes);
  m.record(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return m;
}

bool ValidateConfig(const config::FeedbackConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& field, const std::string& why) {
    *error = loader.ErrorAt(c, field, why);
    return false;
  };
  if (c.database().empty()) return fail("database", "is required (a path to the SQLite file)");
  if (!(c.completion_grace_s() >= 0 && c.completion_grace_s() <= 3600)) return fail("completion_grace_s", "must be in [0, 3600]");
  if (!(c.stale_after_s() > 0 && c.stale_after_s() <= 7 * 86400)) return fail("stale_after_s", "must be in (0, 604800]");
  if (c.max_in_flight() < 1 || c.max_in_flight() > 100000) return fail("max_in_flight", "must be in [1, 100000]");
  if (c.max_steps() < 1 || c.max_steps() > 100000) return fail("max_steps", "must be in [1, 100000]");
  return true;
}

FeedbackNode::FeedbackNode(const config::FeedbackConfig& c, ServiceRuntime& rt)
    : config_(c),
      rt_(rt),
      collector_({c.completion_grace_s(), c.stale_after_s(), static_cast<size_t>(c.max_in_flight()),
                  static_cast<size_t>(c.max_steps())}) {}

std::unique_ptr<FeedbackNode> FeedbackNode::Create(const config::FeedbackConfig& config, ServiceRuntime& runtime,
                                                   std::string* error) {
  std::unique_ptr<FeedbackNode> n(new FeedbackNode(config, runtime));
  if (!n->Init(error)) return nullptr;
  return n;
}

bool FeedbackNode::Init(std::string* error) {
  std::string quarantined;
  store_ = store::EpisodeStore::Open(config_.database(), error, &quarantined);
  if (!store_) return false;
  if (!quarantined.empty()) {
    // Its episodes are in the file moved aside, for a user to recover with sqlite3's .recover.
    rt_.counters().Add("databases_quarantined");
    rt_.log().error("{} was damaged; moved aside to {}; storing into a new one", config_.database(), quarantined);
  }
  {
    // Episodes in flight when the last collector stopped go on collecting; the ones whose events
    // were missed while it was down are stored as incomplete when their grace or staleness runs out.
    std::vector<std::string> bad;
    const double now = UnixNow();
    for (auto& r : store_->InFlight(&bad)) {
      rt_.log().info("resuming episode {} of {} ({} steps so far{})", r.episode_id(), r.robot_id(), r.steps_size(),
                     r.has_outcome() ? ", verdict in" : "");
      collector_.Resume(std::move(r), now);
      rt_.counters().Add("episodes_resumed");
    }
    for (const auto& b : bad) rt_.Reject("journal_rejected", config_.database(), b);
  }
  using namespace dds::topics;
  auto& p = rt_.participant();
  records_ = dds::Writer<msg::EpisodeRecordPubSubType>::Create(p, kEpisodeRecords, error);
  if (!records_) return false;
  // The journal topics' writers keep their recent events for this reader (QosClass::kJournal): a
  // collector that comes back reads them again, and what it stored already is counted and dropped.
  const auto replay = p.JournalReplayQos();
  tasks_ = rt_.Subscribe<msg::TaskPubSubType>(kTasks, [this](const msg::Task& t) {
    std::vector<records::GoalRecord> goals;
    for (const auto& g : t.goals()) goals.push_back(ToRecord(g));
    OnEvent("task", t.robot_id(), t.episode_id(), [&](double now, std::string* why) {
      return collector_.OnTask(now, t.robot_id(), t.episode_id(), t.task_id(), t.instruction(), goals, why);
    });
  }, error);
  assignments_ = rt_.Subscribe<msg::EpisodeAssignmentPubSubType>(kAssignments, [this](const msg::EpisodeAssignment& a) {
    OnEvent("assignment", a.robot_id(), a.episode_id(), [&](double now, std::string* why) {
      return collector_.OnAssignment(now, a.robot_id(), a.episode_id(), a.home_seed(), why);
    });
  }, error, &replay);
  actions_ = rt_.Subscribe<msg::ActionPubSubType>(kActions, [this](const msg::Action& a) {
    const records::StepRecord s = ToRecord(a);
    OnEvent("action", a.robot_id(), a.episode_id(), [&](double now, std::string* why) {
      return collector_.OnAction(now, a.robot_id(), a.episode_id(), a.step_index(), s, why);
    });
  }, error, &replay);
  results_ = rt_.Subscribe<msg::ActionResultPubSubType>(kActionResults, [this](const msg::ActionResult& r) {
    OnEvent("result", r.robot_id(), r.episode_id(), [&](double now, std::string* why) {
      return collector_.OnResult(now, r.robot_id(), r.episode_id(), r.action_id(), r.success(), r.calls_executed(),
                                 r.failure_reason(), r.travel_m(), r.sim_steps(), why);
    });
  }, error, &replay);
  step_feedback_ = rt_.Subscribe<msg::StepFeedbackPubSubType>(kStepFeedback, [this](const msg::StepFeedback& f) {
    OnEvent("step feedback", f.robot_id(), f.episode_id(), [&](double now, std::string* why) {
      return collector_.OnStepFeedback(now, f.robot_id(), f.episode_id(), f.action_id(), f.target_reached(), f.reason(), why);
    });
  }, error, &replay);
  task_feedback_ = rt_.Subscribe<msg::TaskFeedbackPubSubType>(kTaskFeedback, [this](const msg::TaskFeedback& f) {
    records::OutcomeRecord o;
    o.set_success(f.success());
    o.set_percent_complete(f.percent_complete());
    o.set_sim_steps(f.sim_steps());
    o.set_planning_cycles(f.planning_cycles());
    o.set_rearrangements(f.rearrangements());
    o.set_extraneous_actions(f.extraneous_actions());
    o.set_travel_m(f.travel_m());
    OnEvent("task feedback", f.robot_id(), f.episode_id(), [&](double now, std::string* why) {
      return collector_.OnTaskFeedback(now, f.robot_id(), f.episode_id(), o, why);
    });
  }, error, &replay);
  maps_ = rt_.Subscribe<msg::StaticMapPubSubType>(kStaticMap, [this](const msg::StaticMap& m) {
    std::map<std::string, std::string> room_type;
    for (const auto& r : m.rooms()) room_type[r.id()] = dds::RoomTypeName(r.type());
    std::vector<records::FurnitureRecord> furniture;
    for (const auto& f : m.furniture()) {
      records::FurnitureRecord fr;
      fr.set_id(f.id());
      fr.set_type(f.type());
      fr.set_room_id(f.room_id());
      fr.set_room_type(room_type.count(f.room_id()) ? room_type[f.room_id()] : "room");
      furniture.push_back(fr);
    }
    OnEvent("static map", m.robot_id(), m.episode_id(), [&](double now, std::string* why) {
      return collector_.OnStaticMap(now, m.robot_id(), m.episode_id(), furniture, why);
    });
  }, error);
  memory_ = rt_.Subscribe<msg::MemoryStatePubSubType>(kMemoryState, [this](const msg::MemoryState& m) {
    // The memory publishes a state per frame too; only the first one that includes a new step's
    // result is the step's "memory after".
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (m.last_action_id().empty() || memory_step_[m.robot_id()] == m.last_action_id()) return;
      memory_step_[m.robot_id()] = m.last_action_id();
    }
    std::vector<records::Sighting> seen;
    for (const auto& e : m.entities()) {
      if (e.is_static()) continue;
      if (e.relations().empty() && e.state() == "held") {
        records::Sighting x;
        x.set_category(e.category());
        x.set_name(e.name());
        x.set_state("held");
        x.set_observations(e.observations());
        x.set_confidence(e.confidence());
        seen.push_back(x);
      }
      for (const auto& rel : e.relations()) {
        records::Sighting x;
        x.set_category(e.category());
        x.set_name(e.name());
        x.set_state(e.state());
        x.set_relation(rel.predicate());
        x.set_target(rel.target());
        x.set_observations(e.observations());
        x.set_confidence(e.confidence());
        seen.push_back(x);
      }
    }
    OnEvent("memory state", m.robot_id(), m.episode_id(), [&](double now, std::string* why) {
      return collector_.OnMemoryAfter(now, m.robot_id(), m.episode_id(), m.last_action_id(), seen, why);
    });
  }, error);
  return tasks_ && assignments_ && actions_ && results_ && step_feedback_ && task_feedback_ && maps_ && memory_;
}

template <class F>
void FeedbackNode::OnEvent(const char* topic, const std::string& robot, const std::string& episode, F apply) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double now = UnixNow();
  const std::string what = std::string(topic) + " of episode " + episode + " (" + robot + ")";
  if (!collector_.InFlight(episode) && store_->Has(episode)) {
    // Idempotent by episode_id: a replayed or duplicated stream never stores an episode twice.
    rt_.counters().Add("events_of_stored_episodes");
    return;
  }
  std::string why;
  if (!apply(now, &why)) {
    rt_.Reject("events_refused", what, why);
    return;
  }
  rt_.counters().Add("events");
  std::string error;
  if (const auto* r = collector_.InFlight(episode); r && !store_->Journal(*r, now, &error)) {
    rt_.Reject("journal_errors", what, error);
  }
  StoreFinished(now);
}

void FeedbackNode::StoreFinished(double now) {
  std::vector<std::string> never_tasked;
  auto finished = collector_.TakeFinished(now, &never_tasked);
  for (const auto& episode : never_tasked) {
    rt_.counters().Add("episodes_never_tasked");
    rt_.log().debug("{}: no task, step or verdict ever came (an idle start-up's map): not an episode", episode);
    if (std::string error; !store_->Discard(episode, &error)) rt_.Reject("journal_errors", episode, error);
  }
  for (auto& r : finished) {
    bool inserted = false;
    std::string error;
    if (!store_->Commit(r, now, &inserted, &error)) {
      // Kept in the journal: the next start resumes it and tries again.
      rt_.Reject("store_errors", "episode " + r.episode_id(), error);
      continue;
    }
    if (!inserted) {
      rt_.counters().Add("duplicate_episodes");
      continue;
    }
    rt_.counters().Add(r.complete() ? "episodes_stored" : "episodes_incomplete");
    if (!r.complete()) rt_.log().warn("episode {} stored as incomplete: {}", r.episode_id(), r.incomplete_reason());
    rt_.log().info("stored episode {} of {}: {} steps, {}", r.episode_id(), r.robot_id(), r.steps_size(),
                   r.has_outcome() ? (r.outcome().success() ? "success" : "failure") : "no verdict");
    records_->Write(ToMsg(r));
  }
}

int FeedbackNode::Run() {
  rt_.AnnounceReady();
  while (!WaitForShutdown(std::chrono::milliseconds(200))) {
    std::lock_guard<std::mutex> lock(mutex_);
    StoreFinished(UnixNow());
    // Readers this writer knows (its side of the match): a launcher waits on it before any
    // episode starts, since a volatile record written before then never reaches that reader.
    rt_.counters().Get("record_readers") = static_cast<int64_t>(records_->matched());
  }
  return kExitOk;
}

}  // namespace mnemo::feedback
