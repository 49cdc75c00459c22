// The feedback process, killed with SIGKILL in the middle of a stream of episodes and restarted
// on the same database: every completed episode is stored exactly once, the one in flight at the
// kill is picked up from the journal, and a replayed stream stores nothing twice.
#include <signal.h>
#include <sqlite3.h>

#include <map>
#include <optional>

#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "dds/topics.h"
#include "dds_test_support.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;
using namespace dds::topics;

// The judge's and the planner's side of episodes, written from this process.
struct Streams {
  std::unique_ptr<dds::Writer<msg::TaskPubSubType>> tasks;
  std::unique_ptr<dds::Writer<msg::ActionPubSubType>> actions;
  std::unique_ptr<dds::Writer<msg::ActionResultPubSubType>> results;
  std::unique_ptr<dds::Writer<msg::StepFeedbackPubSubType>> steps;
  std::unique_ptr<dds::Writer<msg::TaskFeedbackPubSubType>> verdicts;

  static Streams Open(dds::Participant& p, std::string* error) {
    Streams s;
    s.tasks = dds::Writer<msg::TaskPubSubType>::Create(p, kTasks, error);
    s.actions = dds::Writer<msg::ActionPubSubType>::Create(p, kActions, error);
    s.results = dds::Writer<msg::ActionResultPubSubType>::Create(p, kActionResults, error);
    s.steps = dds::Writer<msg::StepFeedbackPubSubType>::Create(p, kStepFeedback, error);
    s.verdicts = dds::Writer<msg::TaskFeedbackPubSubType>::Create(p, kTaskFeedback, error);
    return s;
  }
  std::vector<dds::WriterBase*> all() { return {tasks.get(), actions.get(), results.get(), steps.get(), verdicts.get()}; }
  // After a crash: the dead reader is dropped once its lease ran out.
  bool Unmatched() {
    for (auto* w : all())
      if (!w->WaitForMatchedAtMost(0, 20s)) return false;
    return true;
  }
  bool Matched() {
    for (auto* w : all())
      if (!w->WaitForMatched(1, 20s)) return false;
    return true;
  }
  // Written and acknowledged by the reader: from here on the sample is the collector's.
  template <class W, class M>
  static void Send(W& w, const M& m) {
    ASSERT_TRUE(w->Write(m));
    ASSERT_TRUE(w->WaitForAcknowledgments(10s));
  }
};

constexpr int kSteps = 3;

// Event `k` of episode `ep` (0: task, 1..3*kSteps: action/result/step value, last: verdict).
void SendEvent(Streams& s, const std::string& ep, int k) {
  const int n_events = 2 + 3 * kSteps;
  ASSERT_LT(k, n_events);
  if (k == 0) {
    msg::Task t;
    t.robot_id("robot_0");
    t.episode_id(ep);
    t.task_id(ep);
    t.instruction("Put the mug on the table");
    msg::GoalPredicate g;
    g.predicate("on");
    g.subject("Mug");
    g.target("DiningTable");
    t.goals().push_back(g);
    Streams::Send(s.tasks, t);
    return;
  }
  if (k == n_events - 1) {
    msg::TaskFeedback f;
    f.robot_id("robot_0");
    f.episode_id(ep);
    f.task_id(ep);
    f.success(true);
    f.percent_complete(1.0);
    Streams::Send(s.verdicts, f);
    return;
  }
  const int step = (k - 1) / 3;
  const std::string id = ep + "_a" + std::to_string(step);
  const bool reached = step != 1;  // the middle step fails: the last one is its sibling
  switch ((k - 1) % 3) {
    case 0: {
      msg::Action a;
      a.robot_id("robot_0");
      a.episode_id(ep);
      a.task_id(ep);
      a.action_id(id);
      a.step_index(step);
      a.program(step == kSteps - 1 ? "done()" : "pick(\"mug_1\")");
      msg::SkillCall c;
      c.skill(step == kSteps - 1 ? msg::SKILL_DONE : msg::SKILL_PICK);
      if (step != kSteps - 1) c.args().push_back("mug_1");
      a.calls().push_back(c);
      Streams::Send(s.actions, a);
      break;
    }
    case 1: {
      msg::ActionResult r;
      r.robot_id("robot_0");
      r.episode_id(ep);
      r.action_id(id);
      r.success(reached);
      r.calls_executed(1);
      r.failure_reason(reached ? "" : "no Mug in view near the commanded position");
      r.cause(reached ? msg::CAUSE_NONE : msg::CAUSE_NOT_FOUND);
      Streams::Send(s.results, r);
      break;
    }
    default: {
      msg::StepFeedback f;
      f.robot_id("robot_0");
      f.episode_id(ep);
      f.action_id(id);
      f.target_reached(reached);
      Streams::Send(s.steps, f);
      break;
    }
  }
}

std::map<std::string, std::pair<int, int>> StoredEpisodes(const std::string& path) {
  std::map<std::string, std::pair<int, int>> out;  // episode -> (rows, restarts)
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* q = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, "SELECT episode_id, restarts, complete FROM episodes", -1, &q, nullptr), SQLITE_OK);
  while (q && sqlite3_step(q) == SQLITE_ROW) {
    auto& e = out[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))];
    ++e.first;
    e.second = sqlite3_column_int(q, 1);
    EXPECT_EQ(sqlite3_column_int(q, 2), 1) << "stored as incomplete";
  }
  sqlite3_finalize(q);
  sqlite3_close(db);
  return out;
}

TEST(FeedbackSystem, SigkillMidStreamLosesNoAcknowledgedEventAndStoresEachEpisodeOnce) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string db = test::TempDir("feedback_sigkill") + "/feedback.db";
  const std::vector<std::string> argv = {"feedback", "--domain", domain, "--set", "database=" + db,
                                         "--set", "service.health_period_s=0.2",
                                         // peers drop the killed process after 1.5 s, not 20 s
                                         "--set", "service.dds.lease_duration_s=1.5"};
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Streams s = Streams::Open(*p, &error);
  Inbox<msg::EpisodeRecord> published;
  Inbox<msg::Health> health;
  auto records = dds::Reader<msg::EpisodeRecordPubSubType>::Create(
      *p, kEpisodeRecords, [&](const msg::EpisodeRecord& r) { published.Push(r); }, &error);
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(
      *p, kHealth, [&](const msg::Health& h) { if (h.service() == "feedback") health.Push(h); }, &error);
  ASSERT_TRUE(s.tasks && s.actions && s.results && s.steps && s.verdicts && records && health_reader) << error;

  auto feedback = test::StartReady(argv);
  ASSERT_TRUE(feedback);
  ASSERT_TRUE(s.Matched());
  ASSERT_TRUE(records->WaitForMatched(1, 20s));

  constexpr int kEpisodes = 8;
  constexpr int kKillEpisode = 4, kKillAfterEvent = 4;  // mid-episode: step 1's action is in
  const int n_events = 2 + 3 * kSteps;
  for (int e = 0; e < kEpisodes; ++e) {
    const std::string ep = "ep_" + std::to_string(e);
    for (int k = 0; k < n_events; ++k) {
      SendEvent(s, ep, k);
      if (e == kKillEpisode && k == kKillAfterEvent) {
        // The episodes before are stored first (they then count no restart): sent back to back,
        // the last of them was at times still unstored when the kill came (3 runs in 4 alone).
        ASSERT_TRUE(published.WaitFor([](const msg::EpisodeRecord& r) { return r.episode_id() == "ep_3"; }, 30s));
        feedback->Signal(SIGKILL);
        feedback->Wait(10s);
        ASSERT_TRUE(s.Unmatched());
        feedback = test::StartReady(argv);
        ASSERT_TRUE(feedback);
        ASSERT_TRUE(s.Matched());
      }
    }
  }
  ASSERT_TRUE(records->WaitForMatched(1, 20s));
  // Every episode stored: the ones of the first process and of the second (records are events:
  // the ones published before the kill may or may not have reached us first, so the database
  // is the judge).
  ASSERT_TRUE(published.WaitFor([](const msg::EpisodeRecord& r) { return r.episode_id() == "ep_7"; }, 30s));

  // A duplicated stream: episode 2 again, whole. Nothing new is stored; the events are counted.
  for (int k = 0; k < n_events; ++k) SendEvent(s, "ep_2", k);
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) {
    for (const auto& c : h.counters())
      if (c.name() == "events_of_stored_episodes" && c.value() >= n_events - 1) return true;
    return false;
  }, 20s));

  const auto stored = StoredEpisodes(db);
  EXPECT_EQ(stored.size(), static_cast<size_t>(kEpisodes));
  for (int e = 0; e < kEpisodes; ++e) {
    const auto it = stored.find("ep_" + std::to_string(e));
    ASSERT_NE(it, stored.end()) << "ep_" << e << " not stored";
    EXPECT_EQ(it->second.first, 1) << "ep_" << e;
    EXPECT_EQ(it->second.second, e == kKillEpisode ? 1 : 0) << "ep_" << e << " restarts";
  }
  const auto ep4 = published.WaitFor([](const msg::EpisodeRecord& r) { return r.episode_id() == "ep_4"; }, 5s);
  ASSERT_TRUE(ep4);
  ASSERT_EQ(ep4->nodes().size(), static_cast<size_t>(kSteps));
  EXPECT_EQ(ep4->nodes()[2].parent_node_id(), 0);  // the failed step 1 and the retry are siblings
  EXPECT_FALSE(ep4->nodes()[1].step_value());
  EXPECT_EQ(feedback->Stop(), 0);
}

// A database that cannot grow (its size limit, as a full disk would): the collector turns
// DEGRADED, and its health names the file and the want of space, not a vague store error; the
// finished episodes it could not store are kept, and a stop with some still unstored says so in
// its exit code rather than dropping them silently.
TEST(FeedbackSystem, OutOfSpaceTurnsDegradedNamingTheDatabaseAndAStopWithEpisodesUnstoredFails) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string db = test::TempDir("feedback_full") + "/feedback.db";
  const std::vector<std::string> argv = {"feedback", "--domain", domain, "--set", "database=" + db,
                                         "--set", "service.health_period_s=0.2", "--set", "max_database_mib=0.001",
                                         "--set", "completion_grace_s=0"};
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Streams s = Streams::Open(*p, &error);
  Inbox<msg::Health> health;
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(
      *p, kHealth, [&](const msg::Health& h) { if (h.service() == "feedback") health.Push(h); }, &error);
  ASSERT_TRUE(s.tasks && s.actions && s.results && s.steps && s.verdicts && health_reader) << error;
  auto feedback = test::StartReady(argv);
  ASSERT_TRUE(feedback);
  ASSERT_TRUE(s.Matched());
  auto degraded = [](const msg::Health& h) { return h.state() == msg::SERVICE_DEGRADED; };
  std::optional<msg::Health> h;
  // The file holds its schema and no page more: an episode or two fill what room its pages had.
  for (int e = 0; e < 40 && !h; ++e) {
    for (int k = 0; k < 2 + 3 * kSteps; ++k) SendEvent(s, "ep_" + std::to_string(e), k);
    h = health.WaitFor(degraded, e < 39 ? 1s : 20s);
  }
  ASSERT_TRUE(h) << "never DEGRADED";
  EXPECT_NE(h->last_error().find("no space left for " + db), std::string::npos) << h->last_error();
  bool counted = false;
  for (const auto& c : h->counters()) counted = counted || (c.name() == "out_of_space" && c.value() > 0);
  EXPECT_TRUE(counted);
  EXPECT_NE(feedback->Stop(), 0) << "stopped with episodes unstored, and said nothing";
}

// A collector process, the judge's and planner's streams from one participant and a forger's
// from another, and what the collector publishes: its stored records and its health.
struct ForgeBench {
  std::string db;
  std::unique_ptr<dds::Participant> p, forger;
  Streams s, f;
  Inbox<msg::EpisodeRecord> published;
  Inbox<msg::Health> health;
  std::unique_ptr<dds::Reader<msg::EpisodeRecordPubSubType>> records;
  std::unique_ptr<dds::Reader<msg::HealthPubSubType>> health_reader;
  std::unique_ptr<Subprocess> feedback;
};

// Fails the test (an empty bench) when any part cannot be made or matched.
void OpenForgeBench(const std::string& name, const std::vector<std::string>& sets, ForgeBench* b) {
  const std::string domain = std::to_string(test::TestDomain());
  b->db = test::TempDir(name) + "/feedback.db";
  b->p = test::TestParticipant("mnemo/judge");
  b->forger = test::TestParticipant("mnemo/forger");
  ASSERT_TRUE(b->p && b->forger);
  std::string error;
  b->s = Streams::Open(*b->p, &error);
  b->f = Streams::Open(*b->forger, &error);
  b->records = dds::Reader<msg::EpisodeRecordPubSubType>::Create(
      *b->p, kEpisodeRecords, [b](const msg::EpisodeRecord& r) { b->published.Push(r); }, &error);
  b->health_reader = dds::Reader<msg::HealthPubSubType>::Create(
      *b->p, kHealth, [b](const msg::Health& h) { if (h.service() == "feedback") b->health.Push(h); }, &error);
  ASSERT_TRUE(b->records && b->health_reader) << error;
  std::vector<std::string> argv = {"feedback", "--domain", domain, "--set", "database=" + b->db, "--set",
                                   "service.health_period_s=0.2"};
  for (const auto& set : sets) {
    argv.push_back("--set");
    argv.push_back(set);
  }
  b->feedback = test::StartReady(argv);
  ASSERT_TRUE(b->feedback);
  ASSERT_TRUE(b->s.Matched() && b->f.Matched() && b->records->WaitForMatched(1, 20s));
}

// Another process on the domain (a second stack, a `mnemo play`) speaks for a robot whose judge and
// planner are alive: its verdict, step values and actions are refused and counted, and the episode
// is stored as the real judge saw it (before: the forged verdict became the stored one and the
// real steps were dropped).
TEST(FeedbackSystem, AnotherProcessCannotForgeAStoredVerdictOrStepValue) {
  ForgeBench b;
  OpenForgeBench("feedback_forged", {}, &b);
  if (HasFatalFailure()) return;
  Streams& s = b.s;
  Streams& f = b.f;
  auto& published = b.published;
  auto& health = b.health;
  auto& feedback = b.feedback;

  // The real stream up to step 0's value (acknowledged: the collector has it, so its processes
  // speak for robot_0), then the forger's verdict, step value and action for the same episode.
  const std::string ep = "ep_forged";
  for (int k = 0; k <= 3; ++k) SendEvent(s, ep, k);
  msg::TaskFeedback verdict;
  verdict.robot_id("robot_0");
  verdict.episode_id(ep);
  verdict.task_id(ep);
  verdict.success(false);
  verdict.sim_steps(999);
  Streams::Send(f.verdicts, verdict);
  msg::StepFeedback step;
  step.robot_id("robot_0");
  step.episode_id(ep);
  step.action_id(ep + "_a0");
  step.target_reached(false);
  Streams::Send(f.steps, step);
  msg::Action ghost;
  ghost.robot_id("robot_0");
  ghost.episode_id(ep);
  ghost.task_id(ep);
  ghost.action_id("ghost");
  ghost.step_index(7);
  ghost.program("done()");
  msg::SkillCall done;
  done.skill(msg::SKILL_DONE);
  ghost.calls().push_back(done);
  Streams::Send(f.actions, ghost);
  msg::Task task;
  task.robot_id("robot_0");
  task.episode_id(ep);
  task.task_id(ep);
  task.instruction("Throw the mug away");
  msg::GoalPredicate goal;  // well-formed: only its sender is wrong
  goal.predicate("in");
  goal.subject("Mug");
  goal.target("GarbageCan");
  task.goals().push_back(goal);
  Streams::Send(f.tasks, task);
  for (int k = 4; k < 2 + 3 * kSteps; ++k) SendEvent(s, ep, k);

  const auto stored = published.WaitFor([&](const msg::EpisodeRecord& r) { return r.episode_id() == ep; }, 30s);
  ASSERT_TRUE(stored) << "the episode was not stored";
  EXPECT_TRUE(stored->outcome().success()) << "the forged verdict was stored";
  EXPECT_NE(stored->outcome().sim_steps(), 999u);
  ASSERT_EQ(stored->nodes().size(), static_cast<size_t>(kSteps)) << "a forged action became a step";
  EXPECT_TRUE(stored->nodes()[0].step_value()) << "the forged step value overwrote the judge's";
  EXPECT_EQ(stored->task().instruction(), "Put the mug on the table") << "the forged task became the stored one";
  auto counted = [&](const std::string& counter) {
    return health.WaitFor([&](const msg::Health& h) { return dds::CounterIn(h, counter) >= 1; }, 10s).has_value();
  };
  EXPECT_TRUE(counted("foreign/mnemo/feedback/task"));
  EXPECT_TRUE(counted("foreign/mnemo/feedback/step"));
  EXPECT_TRUE(counted("foreign/mnemo/planner/actions"));
  EXPECT_TRUE(counted("foreign/mnemo/planner/tasks"));
  EXPECT_EQ(feedback->Stop(), 0);
}

// Another writer floods the collector with actions for 300 robots no camera_source speaks for
// (made-up ids: no pin can refuse them, the forger is the first to speak for each), more than its
// max_in_flight (the default, 256). A real episode that follows is still stored, complete; the
// ghosts are evicted or go stale unstored, each counted, and none becomes a record.
TEST(FeedbackSystem, AFloodOfGhostActionsForMadeUpRobotsNeitherLocksOutARealEpisodeNorIsStored) {
  ForgeBench b;
  OpenForgeBench("feedback_ghosts", {"stale_after_s=3"}, &b);
  if (HasFatalFailure()) return;
  Streams& s = b.s;
  Streams& f = b.f;
  auto& published = b.published;
  auto& health = b.health;
  auto& feedback = b.feedback;
  const std::string& db = b.db;

  msg::SkillCall done;
  done.skill(msg::SKILL_DONE);
  for (int k = 0; k < 300; ++k) {
    msg::Action ghost;
    ghost.robot_id("ghost_" + std::to_string(k));
    ghost.episode_id("ghost_ep_" + std::to_string(k));
    ghost.task_id(ghost.episode_id());
    ghost.action_id("a0");
    ghost.program("done()");
    ghost.calls().push_back(done);
    ASSERT_TRUE(f.actions->Write(ghost));
  }
  ASSERT_TRUE(f.actions->WaitForAcknowledgments(20s));
  // The collector took them all: with 256 in flight, 44 made room for the rest.
  EXPECT_TRUE(health.WaitFor([&](const msg::Health& h) { return dds::CounterIn(h, "episodes_evicted_unjudged") >= 44; },
                             20s))
      << "the ghosts did not fill max_in_flight";

  // The real episode (its judge's verdict and step values come from the judge process).
  const std::string ep = "ep_real";
  for (int k = 0; k < 2 + 3 * kSteps; ++k) SendEvent(s, ep, k);
  const auto stored = published.WaitFor([&](const msg::EpisodeRecord& r) { return r.episode_id() == ep; }, 30s);
  ASSERT_TRUE(stored) << "the real episode was not stored";
  EXPECT_TRUE(stored->outcome().success());
  // The ghosts left go stale (3 s) and leave unstored.
  EXPECT_TRUE(health.WaitFor([&](const msg::Health& h) {
    return dds::CounterIn(h, "episodes_never_judged") + dds::CounterIn(h, "episodes_evicted_unjudged") >= 300;
  }, 30s)) << "the ghosts were neither evicted nor dropped";
  EXPECT_EQ(feedback->Stop(), 0);
  const auto rows = StoredEpisodes(db);
  EXPECT_EQ(rows.size(), 1u) << "a ghost became a record";  // (StoredEpisodes checks each row is complete)
  EXPECT_EQ(rows.count(ep), 1u);
}

}  // namespace
}  // namespace mnemo
