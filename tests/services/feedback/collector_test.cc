// The feedback collector's core: trees, completion, limits, resume; and the SQLite store.
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "collector.h"
#include "datasets.h"
#include "store/episode_store.h"
#include "test_support.h"

namespace mnemo::feedback {
namespace {

records::StepRecord Step(const std::string& action_id, const std::string& program) {
  records::StepRecord s;
  s.set_action_id(action_id);
  s.set_program(program);
  s.add_calls()->set_skill(program.substr(0, program.find('(')));
  return s;
}

records::OutcomeRecord Outcome(bool success) {
  records::OutcomeRecord o;
  o.set_success(success);
  o.set_percent_complete(success ? 1.0 : 0.5);
  return o;
}

// An episode of `reached.size()` steps, step k reaching its target when reached[k].
void Feed(Collector& c, double t, const std::string& ep, const std::vector<bool>& reached, bool success) {
  std::string why;
  ASSERT_TRUE(c.OnTask(t, "robot_0", ep, ep, "Put the mug on the table", {}, &why)) << why;
  for (size_t k = 0; k < reached.size(); ++k) {
    const std::string id = ep + "_a" + std::to_string(k);
    ASSERT_TRUE(c.OnAction(t, "robot_0", ep, k, Step(id, "pick(\"mug_1\")"), &why)) << why;
    ASSERT_TRUE(c.OnResult(t, "robot_0", ep, id, reached[k], 1, reached[k] ? "" : "not in view", 1.0, k + 1, FailureCause::kNone, "", &why));
    ASSERT_TRUE(c.OnStepFeedback(t, "robot_0", ep, id, reached[k], "", &why));
  }
  ASSERT_TRUE(c.OnTaskFeedback(t, "robot_0", ep, Outcome(success), &why));
}

TEST(FeedbackTree, AFailedStepIsALeafAndTheRetryFromTheSameStateItsSibling) {
  Collector c({});
  // ok, fail, fail, ok, ok: steps 1, 2 and 3 are tried from the state step 0 reached.
  Feed(c, 0, "ep", {true, false, false, true, true}, true);
  const auto done = c.TakeFinished(0);
  ASSERT_EQ(done.size(), 1u);
  const auto& r = done[0];
  EXPECT_TRUE(r.complete()) << r.incomplete_reason();
  ASSERT_EQ(r.steps_size(), 5);
  const std::vector<int> parents = {-1, 0, 0, 0, 3};
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r.steps(k).parent_node_id(), parents[k]) << k;
  // Task values: positive only on reached steps of a successful task.
  const std::vector<bool> task_values = {true, false, false, true, true};
  for (int k = 0; k < 5; ++k) EXPECT_EQ(r.steps(k).task_value(), task_values[k]) << k;
}

TEST(FeedbackTree, AFailedTaskLabelsEveryNodeNegative) {
  Collector c({});
  Feed(c, 0, "ep", {true, true, false}, false);
  const auto done = c.TakeFinished(0);
  ASSERT_EQ(done.size(), 1u);
  for (const auto& s : done[0].steps()) EXPECT_FALSE(s.task_value());
  EXPECT_TRUE(done[0].steps(0).step_value());  // the step value is the step's own
}

TEST(FeedbackTree, EventsInAnyOrderGiveTheSameTree) {
  Collector in_order({}), shuffled({});
  Feed(in_order, 0, "ep", {true, false, true}, true);
  std::string why;
  // Verdict first, then results before their actions, step values last, steps backwards.
  ASSERT_TRUE(shuffled.OnTaskFeedback(0, "robot_0", "ep", Outcome(true), &why));
  const std::vector<bool> reached = {true, false, true};
  for (int k = 2; k >= 0; --k) {
    const std::string id = "ep_a" + std::to_string(k);
    ASSERT_TRUE(shuffled.OnResult(0, "robot_0", "ep", id, reached[k], 1, reached[k] ? "" : "not in view", 1.0, k + 1, FailureCause::kNone, "", &why));
    ASSERT_TRUE(shuffled.OnAction(0, "robot_0", "ep", k, Step(id, "pick(\"mug_1\")"), &why));
  }
  EXPECT_TRUE(shuffled.TakeFinished(0).empty());  // no step values and no task yet
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(shuffled.OnStepFeedback(0, "robot_0", "ep", "ep_a" + std::to_string(k), reached[k], "", &why));
  ASSERT_TRUE(shuffled.OnTask(0, "robot_0", "ep", "ep", "Put the mug on the table", {}, &why));
  const auto a = in_order.TakeFinished(0), b = shuffled.TakeFinished(0);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  ASSERT_EQ(a[0].steps_size(), b[0].steps_size());
  for (int k = 0; k < a[0].steps_size(); ++k) {
    EXPECT_EQ(a[0].steps(k).action_id(), b[0].steps(k).action_id());
    EXPECT_EQ(a[0].steps(k).parent_node_id(), b[0].steps(k).parent_node_id());
    EXPECT_EQ(a[0].steps(k).task_value(), b[0].steps(k).task_value());
  }
}

TEST(FeedbackCollector, AMissingStepValueWaitsForTheGraceThenStoresIncompleteSayingWhat) {
  Collector c({/*completion_grace_s=*/5.0, /*stale_after_s=*/100.0});
  std::string why;
  ASSERT_TRUE(c.OnTask(0, "robot_0", "ep", "ep", "x", {}, &why));
  ASSERT_TRUE(c.OnAction(0, "robot_0", "ep", 0, Step("a0", "done()"), &why));
  ASSERT_TRUE(c.OnResult(0, "robot_0", "ep", "a0", true, 1, "", 0, 1, FailureCause::kNone, "", &why));
  ASSERT_TRUE(c.OnTaskFeedback(1, "robot_0", "ep", Outcome(true), &why));
  EXPECT_TRUE(c.TakeFinished(5.9).empty());
  const auto done = c.TakeFinished(6.0);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_FALSE(done[0].complete());
  EXPECT_EQ(done[0].incomplete_reason(), "no step feedback for a0");
  EXPECT_EQ(c.in_flight(), 0u);
}

// A failed step keeps its cause typed, and a not-found pick what the close look saw (the EPM
// dataset's corrections read these, never the reason's words).
TEST(FeedbackCollector, AFailedStepKeepsItsCauseAndTheCloseLooksReport) {
  Collector c({/*completion_grace_s=*/5.0, /*stale_after_s=*/100.0});
  std::string why;
  ASSERT_TRUE(c.OnTask(0, "robot_0", "ep", "ep", "x", {}, &why));
  ASSERT_TRUE(c.OnAction(0, "robot_0", "ep", 0, Step("a0", "pick(mug_3)"), &why));
  ASSERT_TRUE(c.OnResult(0, "robot_0", "ep", "a0", false, 0, "pick: no mug_3 within 15 cm", 0, 1, FailureCause::kNotFound, "Cup",
                         &why));
  ASSERT_TRUE(c.OnAction(0, "robot_0", "ep", 1, Step("a1", "done()"), &why));
  ASSERT_TRUE(c.OnResult(0, "robot_0", "ep", "a1", true, 1, "", 0, 2, FailureCause::kNone, "", &why));
  ASSERT_TRUE(c.OnTaskFeedback(1, "robot_0", "ep", Outcome(false), &why));
  const auto done = c.TakeFinished(10);
  ASSERT_EQ(done.size(), 1u);
  ASSERT_EQ(done[0].steps_size(), 2);
  EXPECT_EQ(done[0].steps(0).failure_cause(), "not_found");
  EXPECT_EQ(done[0].steps(0).seen_instead(), "Cup");
  EXPECT_EQ(done[0].steps(1).failure_cause(), "");
}

// A collector that comes back reads the journal topics again, in no order across topics: a whole
// episode run while it was down may come complete before its assignment. Just after its start it
// waits for the assignment (to the grace); later, an episode no assignment handed out (`mnemo
// task`) is stored at once.
TEST(FeedbackCollector, JustAfterItStartsACompleteEpisodeWaitsForItsAssignment) {
  Collector c({/*completion_grace_s=*/5.0, /*stale_after_s=*/100.0});
  c.Started(100);
  Feed(c, 101, "replayed", {true}, true);
  EXPECT_TRUE(c.TakeFinished(101.5).empty()) << "stored before its assignment could come";
  std::string why;
  ASSERT_TRUE(c.OnAssignment(101.6, "robot_0", "replayed", 2, &why)) << why;
  auto done = c.TakeFinished(101.6);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0].complete());
  EXPECT_EQ(done[0].home_seed(), 2u);
  // None comes: stored complete once the grace after the start is over.
  Feed(c, 102, "never_assigned", {true}, true);
  EXPECT_TRUE(c.TakeFinished(104.9).empty());
  done = c.TakeFinished(105.0);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0].complete());
  EXPECT_FALSE(done[0].has_home_seed());
  // Long after the start, nothing waits.
  Feed(c, 200, "task_of_mnemo_task", {true}, true);
  EXPECT_EQ(c.TakeFinished(200).size(), 1u);
}

TEST(FeedbackCollector, AnEpisodeWithoutAVerdictGoesStale) {
  Collector c({5.0, /*stale_after_s=*/60.0});
  std::string why;
  ASSERT_TRUE(c.OnStaticMap(0, "robot_0", "ep", {}, &why));
  ASSERT_TRUE(c.OnTask(0, "robot_0", "ep", "ep", "x", {}, &why));
  EXPECT_TRUE(c.TakeFinished(59).empty());
  const auto done = c.TakeFinished(60);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_FALSE(done[0].complete());
  EXPECT_NE(done[0].incomplete_reason().find("no task feedback"), std::string::npos) << done[0].incomplete_reason();
}

// A robot whose episode never got its verdict (its camera_source died and was restarted) and
// that starts the next one: the first is stored, incomplete, saying so, after the grace; a verdict
// that comes within the grace still completes it; another robot's episode is not touched.
TEST(FeedbackCollector, AnEpisodeWithoutAVerdictIsOverWhenItsRobotStartsTheNext) {
  Collector c({/*completion_grace_s=*/5.0, /*stale_after_s=*/900.0});
  std::string why;
  for (const auto& [robot, episode] : std::vector<std::pair<std::string, std::string>>{
           {"robot_0", "killed"}, {"robot_1", "other"}, {"robot_2", "late"}}) {
    ASSERT_TRUE(c.OnStaticMap(0, robot, episode, {}, &why));
    ASSERT_TRUE(c.OnTask(0, robot, episode, episode, "x", {}, &why));
  }
  // Another writer's task for robot_0 does not move it on; its judge's map of the next one does.
  ASSERT_TRUE(c.OnTask(5, "robot_0", "forged", "forged", "x", {}, &why));
  EXPECT_TRUE(c.TakeFinished(14).empty());
  ASSERT_TRUE(c.OnStaticMap(10, "robot_0", "next", {}, &why));  // supersedes "killed"
  ASSERT_TRUE(c.OnStaticMap(10, "robot_2", "after", {}, &why)); // supersedes "late"...
  ASSERT_TRUE(c.OnTaskFeedback(12, "robot_2", "late", Outcome(true), &why));  // ...whose verdict crossed it
  const auto verdicts = c.TakeFinished(14.9);
  ASSERT_EQ(verdicts.size(), 1u);  // "late" has all it needs: stored complete, not as superseded
  EXPECT_EQ(verdicts[0].episode_id(), "late");
  EXPECT_TRUE(verdicts[0].complete()) << verdicts[0].incomplete_reason();
  Collector::Dropped dropped;
  const auto done = c.TakeFinished(15, &dropped);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].episode_id(), "killed");
  // The other writer's task for robot_0 was over with "killed": no judge spoke for it, so it
  // leaves unstored.
  EXPECT_EQ(dropped.never_judged, std::vector<std::string>{"forged"});
  EXPECT_FALSE(done[0].complete());
  EXPECT_NE(done[0].incomplete_reason().find("robot_0 started episode next before its verdict"), std::string::npos)
      << done[0].incomplete_reason();
  EXPECT_NE(c.InFlight("other"), nullptr);  // another robot's episode is not touched
}

// An idle camera_source publishes its start-up map for an episode no one assigned: when the robot
// starts a real one, the map-only entry leaves without a record (no incomplete "episode_0" row).
TEST(FeedbackCollector, AnEpisodeThatOnlyEverHadAMapLeavesWithoutARecord) {
  Collector c({/*completion_grace_s=*/5.0, /*stale_after_s=*/900.0});
  std::string why;
  ASSERT_TRUE(c.OnStaticMap(0, "robot_0", "episode_0", {}, &why)) << why;
  ASSERT_TRUE(c.OnStaticMap(1, "robot_0", "real", {}, &why)) << why;
  ASSERT_TRUE(c.OnTask(1, "robot_0", "real", "real", "x", {}, &why)) << why;
  Collector::Dropped dropped;
  EXPECT_TRUE(c.TakeFinished(10, &dropped).empty());
  EXPECT_EQ(dropped.never_tasked, std::vector<std::string>{"episode_0"});
  EXPECT_EQ(c.InFlight("episode_0"), nullptr);
  EXPECT_NE(c.InFlight("real"), nullptr);  // a task came: it is an episode, stored when it is over
  dropped = {};
  const auto stale = c.TakeFinished(1000, &dropped);
  ASSERT_EQ(stale.size(), 1u);
  EXPECT_EQ(stale[0].episode_id(), "real");
  EXPECT_TRUE(dropped.never_tasked.empty());
}

TEST(FeedbackCollector, RefusesAnotherRobotsEventsAndTooManyEpisodesOrSteps) {
  Collector c({5.0, 60.0, /*max_in_flight=*/2, /*max_steps=*/2});
  std::string why;
  ASSERT_TRUE(c.OnStaticMap(0, "robot_0", "a", {}, &why));
  EXPECT_FALSE(c.OnTask(0, "robot_1", "a", "a", "x", {}, &why));
  EXPECT_NE(why.find("belongs to robot_0"), std::string::npos) << why;
  ASSERT_TRUE(c.OnStaticMap(0, "robot_1", "b", {}, &why));
  EXPECT_FALSE(c.OnTask(0, "robot_2", "c", "c", "x", {}, &why));
  EXPECT_NE(why.find("max_in_flight=2"), std::string::npos) << why;
  ASSERT_TRUE(c.OnAction(0, "robot_0", "a", 0, Step("a0", "done()"), &why));
  ASSERT_TRUE(c.OnAction(0, "robot_0", "a", 1, Step("a1", "done()"), &why));
  EXPECT_FALSE(c.OnAction(0, "robot_0", "a", 2, Step("a2", "done()"), &why));
  EXPECT_FALSE(c.OnResult(0, "robot_0", "a", "", true, 1, "", 0, 1, FailureCause::kNone, "", &why));  // no action id
}

// Another writer's actions for robots no camera_source speaks for (made-up ids: no pin can
// refuse them, their sender is the first to speak) fill max_in_flight. Each new episode then takes
// the place of the stalest such ghost, so a real episode is still collected and stored; a judged
// episode is never evicted; ghosts that go stale leave without a record.
TEST(FeedbackCollector, GhostEpisodesNoJudgeSpokeForNeitherLockOutNorBecomeRecords) {
  Collector c({5.0, /*stale_after_s=*/60.0, /*max_in_flight=*/4});
  std::string why;
  ASSERT_TRUE(c.OnStaticMap(0, "robot_0", "live", {}, &why));
  ASSERT_TRUE(c.OnTask(0, "robot_0", "live", "live", "x", {}, &why));
  for (int k = 0; k < 300; ++k) {
    const std::string ghost = "ghost_" + std::to_string(k);
    ASSERT_TRUE(c.OnAction(1 + k * 0.01, ghost, ghost, 0, Step(ghost + "/a0", "done()"), &why)) << why;
  }
  EXPECT_EQ(c.in_flight(), 4u);
  EXPECT_NE(c.InFlight("live"), nullptr) << "a judged episode was evicted";
  EXPECT_NE(c.InFlight("ghost_299"), nullptr);
  // A real episode comes: its map takes a ghost's place.
  ASSERT_TRUE(c.OnStaticMap(10, "robot_1", "real", {}, &why)) << why;
  ASSERT_TRUE(c.OnTask(10, "robot_1", "real", "real", "x", {}, &why));
  ASSERT_TRUE(c.OnAction(10, "robot_1", "real", 0, Step("r0", "done()"), &why));
  ASSERT_TRUE(c.OnResult(10, "robot_1", "real", "r0", true, 1, "", 0, 1, FailureCause::kNone, "", &why));
  ASSERT_TRUE(c.OnStepFeedback(10, "robot_1", "real", "r0", true, "", &why));
  ASSERT_TRUE(c.OnTaskFeedback(10, "robot_1", "real", Outcome(true), &why));
  Collector::Dropped dropped;
  const auto done = c.TakeFinished(10, &dropped);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].episode_id(), "real");
  EXPECT_TRUE(done[0].complete()) << done[0].incomplete_reason();
  EXPECT_EQ(dropped.evicted.size(), 298u);  // 300 ghosts into 3 free places, then one more for "real"
  EXPECT_EQ(dropped.evicted.front(), "ghost_0");  // the stalest first
  // With every place judged, a new episode is refused (never a live one evicted).
  ASSERT_TRUE(c.OnStaticMap(11, "robot_2", "r2", {}, &why));
  ASSERT_TRUE(c.OnStaticMap(11, "robot_3", "r3", {}, &why));
  ASSERT_TRUE(c.OnStaticMap(11, "robot_4", "r4", {}, &why));
  EXPECT_FALSE(c.OnStaticMap(11, "robot_5", "r5", {}, &why));
  EXPECT_NE(why.find("max_in_flight=4 judged"), std::string::npos) << why;
  // Ghosts that go stale leave without a record; judged ones are stored, incomplete.
  Collector ghosts({5.0, 60.0});
  ASSERT_TRUE(ghosts.OnAction(0, "ghost", "g", 0, Step("g0", "done()"), &why));
  ASSERT_TRUE(ghosts.OnTask(0, "ghost", "g", "g", "x", {}, &why));
  dropped = {};
  EXPECT_TRUE(ghosts.TakeFinished(60, &dropped).empty());
  EXPECT_EQ(dropped.never_judged, std::vector<std::string>{"g"});
  EXPECT_EQ(ghosts.in_flight(), 0u);
}

TEST(FeedbackCollector, AResumedEpisodeCompletesAndCountsTheRestart) {
  Collector before({});
  std::string why;
  ASSERT_TRUE(before.OnTask(0, "robot_0", "ep", "ep", "x", {}, &why));
  ASSERT_TRUE(before.OnAction(0, "robot_0", "ep", 0, Step("a0", "done()"), &why));
  records::EpisodeRecord journal = *before.InFlight("ep");
  Collector after({});
  after.Resume(journal, 100);
  ASSERT_TRUE(after.OnResult(101, "robot_0", "ep", "a0", true, 1, "", 0, 1, FailureCause::kNone, "", &why));
  ASSERT_TRUE(after.OnStepFeedback(101, "robot_0", "ep", "a0", true, "", &why));
  ASSERT_TRUE(after.OnTaskFeedback(101, "robot_0", "ep", Outcome(true), &why));
  const auto done = after.TakeFinished(101);
  ASSERT_EQ(done.size(), 1u);
  EXPECT_TRUE(done[0].complete());
  EXPECT_EQ(done[0].restarts(), 1u);
  EXPECT_EQ(done[0].steps(0).program(), "done()");
}

TEST(FeedbackCollector, TheMemoryAfterAStepIsTheFirstStateThatIncludesIt) {
  Collector c({});
  std::string why;
  records::Sighting mug;
  mug.set_category("Mug");
  mug.set_relation("on");
  mug.set_target("counter_top_1");
  records::Sighting bowl = mug;
  bowl.set_category("Bowl");
  ASSERT_TRUE(c.OnMemoryAfter(0, "robot_0", "ep", "a0", {mug}, &why)) << why;
  ASSERT_TRUE(c.OnMemoryAfter(0, "robot_0", "ep", "a0", {mug, bowl}, &why));  // a later frame's state: ignored
  const auto* r = c.InFlight("ep");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->steps_size(), 1);
  ASSERT_EQ(r->steps(0).memory_after_size(), 1);
  EXPECT_EQ(r->steps(0).memory_after(0).category(), "Mug");
}

records::EpisodeRecord Finished(const std::string& ep, const std::vector<bool>& reached, bool success) {
  Collector c({});
  Feed(c, 0, ep, reached, success);
  auto done = c.TakeFinished(0);
  return done.at(0);
}

TEST(EpisodeStore, StoresAnEpisodeOnceAndItsStepsQueryably) {
  const std::string path = test::TempDir("feedback_store") + "/fb.db";
  std::string error;
  auto store = store::EpisodeStore::Open(path, &error);
  ASSERT_TRUE(store) << error;
  const auto r = Finished("ep_1", {true, false, true}, true);
  ASSERT_TRUE(store->Journal(r, 1, &error)) << error;
  bool inserted = false;
  ASSERT_TRUE(store->Commit(r, 2, &inserted, &error)) << error;
  EXPECT_TRUE(inserted);
  ASSERT_TRUE(store->Commit(r, 3, &inserted, &error)) << error;
  EXPECT_FALSE(inserted);  // idempotent by episode_id
  EXPECT_EQ(store->episode_count(), 1);
  EXPECT_TRUE(store->Has("ep_1"));
  std::vector<std::string> bad;
  EXPECT_TRUE(store->InFlight(&bad).empty());  // the journal entry went with the commit
  store.reset();

  // What a user's sqlite3 shell sees (a second connection, WAL mode).
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  auto scalar = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK) << sql;
    std::string v = sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0)
                        ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "";
    sqlite3_finalize(s);
    return v;
  };
  EXPECT_EQ(scalar("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(scalar("SELECT success || ',' || steps || ',' || failed_steps FROM episodes WHERE episode_id='ep_1'"), "1,3,1");
  EXPECT_EQ(scalar("SELECT COUNT(*) FROM steps WHERE episode_id='ep_1' AND parent_node_id=0"), "2");
  EXPECT_EQ(scalar("SELECT skill FROM steps WHERE node_id=1"), "pick");
  sqlite3_close(db);

  store = store::EpisodeStore::Open(path, &error);
  ASSERT_TRUE(store) << error;
  int n = 0;
  ASSERT_TRUE(store->ForEachEpisode([&](const records::EpisodeRecord& e) {
    EXPECT_EQ(e.steps_size(), 3);
    return ++n > 0;
  }, &error)) << error;
  EXPECT_EQ(n, 1);
}

// A file at its size limit refuses the commit, says so (the error names the file, and the store
// knows it was space, not damage), and keeps nothing half-written; with room again, the same
// record goes in.
TEST(EpisodeStore, AFullFileRefusesTheCommitSayingSoAndTakesItOnceThereIsRoom) {
  const std::string path = test::TempDir("feedback_full") + "/fb.db";
  std::string error;
  auto store = store::EpisodeStore::Open(path, &error);
  ASSERT_TRUE(store) << error;
  ASSERT_TRUE(store->LimitSize(0.001, &error)) << error;  // below what the schema holds: no page more
  auto r = Finished("ep_big", std::vector<bool>(200, true), true);
  for (auto& s : *r.mutable_steps()) s.set_failure_reason(std::string(500, 'x'));
  bool inserted = false;
  EXPECT_FALSE(store->Commit(r, 1, &inserted, &error));
  EXPECT_TRUE(store->last_error_was_full()) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_FALSE(store->Has("ep_big"));
  ASSERT_TRUE(store->LimitSize(0, &error)) << error;
  ASSERT_TRUE(store->Commit(r, 2, &inserted, &error)) << error;
  EXPECT_TRUE(inserted);
}

TEST(EpisodeStore, TheJournalKeepsInFlightEpisodesAcrossAReopen) {
  const std::string path = test::TempDir("feedback_journal") + "/fb.db";
  std::string error;
  {
    auto store = store::EpisodeStore::Open(path, &error);
    ASSERT_TRUE(store) << error;
    auto r = Finished("ep_2", {true}, true);
    r.clear_outcome();
    ASSERT_TRUE(store->Journal(r, 1, &error));
    r.add_steps()->set_action_id("a_late");
    ASSERT_TRUE(store->Journal(r, 2, &error));  // replaces, not appends
  }
  auto store = store::EpisodeStore::Open(path, &error);
  ASSERT_TRUE(store) << error;
  std::vector<std::string> bad;
  const auto in_flight = store->InFlight(&bad);
  ASSERT_EQ(in_flight.size(), 1u);
  EXPECT_TRUE(bad.empty());
  EXPECT_EQ(in_flight[0].steps_size(), 2);
  EXPECT_FALSE(in_flight[0].has_outcome());
}

TEST(EpisodeStore, RefusesADatabaseOfAnotherSchemaOrAnUnwritablePath) {
  const std::string dir = test::TempDir("feedback_schema");
  std::string error;
  { ASSERT_TRUE(store::EpisodeStore::Open(dir + "/fb.db", &error)) << error; }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir + "/fb.db").c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE meta SET value='99' WHERE key='schema_version'", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  EXPECT_FALSE(store::EpisodeStore::Open(dir + "/fb.db", &error));
  EXPECT_NE(error.find("schema version 99"), std::string::npos) << error;
  EXPECT_FALSE(store::EpisodeStore::Open(dir + "/no/such/dir/fb.db", &error));
  EXPECT_NE(error.find("no/such/dir/fb.db"), std::string::npos) << error;
}

// 4 KB of random bytes written into the middle of a database with episodes (a disk fault): the
// collector's open moves it aside and starts a new one, saying where; a reader's open refuses it
// with the check's verdict and moves nothing.
TEST(EpisodeStore, ADamagedDatabaseIsRefusedByReadersAndQuarantinedByTheCollector) {
  const std::string path = test::TempDir("feedback_corrupt") + "/fb.db";
  std::string error;
  {
    auto store = store::EpisodeStore::Open(path, &error);
    ASSERT_TRUE(store) << error;
    bool inserted = false;
    for (int k = 0; k < 40; ++k) {
      ASSERT_TRUE(store->Commit(Finished("ep_" + std::to_string(k), {true, false, true}, true), k, &inserted, &error)) << error;
    }
  }
  {
    sqlite3* db = nullptr;  // fold the WAL in, so the damage is to the main file
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(f.tellg());
    ASSERT_GT(size, 16 * 1024);
    f.seekp(size / 2);
    uint32_t x = 12345;
    for (int i = 0; i < 4096; ++i) {
      x = x * 1664525u + 1013904223u;
      f.put(static_cast<char>(x >> 24));
    }
  }
  EXPECT_FALSE(store::EpisodeStore::Open(path, &error));
  EXPECT_NE(error.find("quick_check"), std::string::npos) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
  std::string aside;
  auto store = store::EpisodeStore::Open(path, &error, &aside);
  ASSERT_TRUE(store) << error;
  ASSERT_FALSE(aside.empty());
  EXPECT_EQ(aside.rfind(path + ".quarantined.", 0), 0u) << aside;
  EXPECT_TRUE(std::filesystem::exists(aside.substr(0, aside.find(' ')))) << aside;
  EXPECT_EQ(store->episode_count(), 0);
  bool inserted = false;
  EXPECT_TRUE(store->Commit(Finished("after", {true}, true), 1, &inserted, &error)) << error;
  EXPECT_TRUE(inserted);
}

TEST(EpisodeStore, ADiscardedJournalEntryIsNotResumed) {
  const std::string path = test::TempDir("feedback_discard") + "/fb.db";
  std::string error;
  auto store = store::EpisodeStore::Open(path, &error);
  ASSERT_TRUE(store) << error;
  auto r = Finished("ep_idle", {}, true);
  r.clear_outcome();
  ASSERT_TRUE(store->Journal(r, 1, &error)) << error;
  ASSERT_TRUE(store->Discard("ep_idle", &error)) << error;
  std::vector<std::string> bad;
  EXPECT_TRUE(store->InFlight(&bad).empty());
}

// Every line of `path` parsed; fails the test on a line that is not JSON.
std::vector<nlohmann::json> ReadJsonl(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << path << ": " << line;
    out.push_back(j);
  }
  return out;
}

// A conversational message list: [{role, content}...] with the given last role.
void ExpectMessages(const nlohmann::json& m, const std::string& last_role) {
  ASSERT_TRUE(m.is_array() && !m.empty()) << m.dump();
  for (const auto& x : m) {
    ASSERT_TRUE(x.is_object() && x.size() == 2 && x["role"].is_string() && x["content"].is_string()) << x.dump();
  }
  EXPECT_EQ(m.back()["role"], last_role);
}

std::set<std::string> Keys(const nlohmann::json& j) {
  std::set<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.insert(it.key());
  return k;
}

TEST(Datasets, EachFileFollowsItsSchemaAndItsRowsMatchTheDatabase) {
  const std::string dir = test::TempDir("datasets");
  std::string error;
  auto store = store::EpisodeStore::Open(dir + "/fb.db", &error);
  ASSERT_TRUE(store) << error;
  bool inserted = false;
  // A success with two failed siblings before the retry that worked, a failure with one, and an
  // incomplete episode that is left out.
  ASSERT_TRUE(store->Commit(Finished("a", {true, false, false, true, true}, true), 1, &inserted, &error)) << error;
  ASSERT_TRUE(store->Commit(Finished("b", {true, false, true}, false), 2, &inserted, &error)) << error;
  auto c = Finished("c", {true}, true);
  c.set_complete(false);
  ASSERT_TRUE(store->Commit(c, 3, &inserted, &error)) << error;
  ExportCounts n;
  ASSERT_TRUE(ExportDatasets(*store, dir, &n, &error)) << error;
  EXPECT_EQ(n.episodes, 2);
  EXPECT_EQ(n.skipped_incomplete, 1);

  const auto sft = ReadJsonl(dir + "/sft.jsonl");
  const auto rft = ReadJsonl(dir + "/rft.jsonl");
  const auto pref = ReadJsonl(dir + "/preference.jsonl");
  const auto step = ReadJsonl(dir + "/stepwise.jsonl");
  const auto unp = ReadJsonl(dir + "/unpaired.jsonl");
  // Against the records: reached steps 3 + 2, task-positive steps 3 + 0, pairs 2 + 1, episodes 2,
  // steps 5 + 3.
  EXPECT_EQ(sft.size(), 5u);
  EXPECT_EQ(rft.size(), 3u);
  EXPECT_EQ(pref.size(), 3u);
  EXPECT_EQ(step.size(), 2u);
  EXPECT_EQ(unp.size(), 8u);
  EXPECT_EQ(static_cast<int>(sft.size()), n.sft);
  EXPECT_EQ(static_cast<int>(unp.size()), n.unpaired);
  for (const auto& j : sft) {
    EXPECT_EQ(Keys(j), (std::set<std::string>{"prompt", "completion"}));
    ExpectMessages(j["prompt"], "user");
    ExpectMessages(j["completion"], "assistant");
  }
  for (const auto& j : pref) {
    EXPECT_EQ(Keys(j), (std::set<std::string>{"prompt", "chosen", "rejected"}));
    ExpectMessages(j["chosen"], "assistant");
    ExpectMessages(j["rejected"], "assistant");
  }
  for (const auto& j : unp) {
    EXPECT_EQ(Keys(j), (std::set<std::string>{"prompt", "completion", "label"}));
    EXPECT_TRUE(j["label"].is_boolean());
  }
  for (const auto& j : step) {
    EXPECT_EQ(Keys(j), (std::set<std::string>{"prompt", "completions", "labels"}));
    EXPECT_TRUE(j["prompt"].is_string());
    EXPECT_EQ(j["completions"].size(), j["labels"].size());
  }
  EXPECT_EQ(step[0]["labels"], nlohmann::json::array({true, false, false, true, true}));
  // A later step's prompt carries the earlier steps and their errors.
  const std::string p = unp[2]["prompt"][1]["content"];
  EXPECT_NE(p.find("1. pick(\"mug_1\") -> failed: not in view"), std::string::npos) << p;
}

}  // namespace
}  // namespace mnemo::feedback
