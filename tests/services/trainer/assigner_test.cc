// The assigner: which worker rolls out what, and what happens to the episode of a worker that
// dies, restarts or never starts it.
#include <gtest/gtest.h>

#include <set>

#include "assigner.h"

namespace mnemo::trainer {
namespace {

std::vector<EpisodeSpec> Homes(int n) {
  std::vector<EpisodeSpec> v;
  for (int i = 0; i < n; ++i) v.push_back({static_cast<uint64_t>(10 + i), i % 2});
  return v;
}

AssignerOptions Sequential() {
  AssignerOptions o;
  o.run_id = "run";
  o.sequential = true;
  o.worker_lost_s = 5;
  o.start_timeout_s = 10;
  return o;
}

std::vector<Handout> Poll(Assigner& a, double now) {
  std::vector<std::string> events;
  return a.Poll(now, &events);
}

TEST(Assigner, SequentialHandsEachHomeOnceInOrderAndIsDoneWhenEveryRecordIsIn) {
  EpisodePool pool(Homes(3), {});
  Assigner a(&pool, Sequential(), 1);
  EXPECT_TRUE(Poll(a, 0).empty());  // no worker yet
  a.Heard("robot_0", "cs@h:1", false, 0);
  std::vector<std::string> ids;
  for (int k = 0; k < 3; ++k) {
    const auto out = Poll(a, k);
    ASSERT_EQ(out.size(), 1u) << k;
    EXPECT_EQ(out[0].robot_id, "robot_0");
    EXPECT_EQ(out[0].index, static_cast<size_t>(k));
    EXPECT_TRUE(Poll(a, k + 0.5).empty()) << "one episode at a time per worker";
    a.Heard("robot_0", "cs@h:1", false, k + 0.5);
    a.Started("robot_0", out[0].episode_id, k + 0.5);
    EXPECT_FALSE(a.Done());
    EXPECT_TRUE(a.Finished(out[0].episode_id, true, k != 1, "", k + 0.9));
    ids.push_back(out[0].episode_id);
  }
  EXPECT_EQ(ids[0], "run/home10_task");
  EXPECT_EQ(ids[2], "run/home12_task");
  EXPECT_TRUE(Poll(a, 3).empty());
  EXPECT_TRUE(a.Done());
  EXPECT_EQ(pool.attempts(1), 1u);
  EXPECT_EQ(pool.successes(1), 0u);
  EXPECT_EQ(pool.successes(2), 1u);
  EXPECT_FALSE(a.Finished("run/home12_task", true, true, "", 4)) << "a record counts once";
  EXPECT_EQ(pool.attempts(2), 1u);
}

TEST(Assigner, ALostWorkersEpisodeGoesToTheNextIdleWorkerUnderANewId) {
  EpisodePool pool(Homes(2), {});
  Assigner a(&pool, Sequential(), 1);
  a.Heard("robot_0", "cs0", false, 0);
  a.Heard("robot_1", "cs1", false, 0);
  const auto first = Poll(a, 0);
  ASSERT_EQ(first.size(), 2u);
  a.Started("robot_0", first[0].episode_id, 1);
  a.Started("robot_1", first[1].episode_id, 1);
  // robot_1 finishes and keeps talking; robot_0 goes silent.
  a.Heard("robot_1", "cs1", false, 4);
  ASSERT_TRUE(a.Finished(first[1].episode_id, true, true, "", 4));
  EXPECT_TRUE(Poll(a, 4).empty()) << "the pool is handed out; robot_0 is not lost yet";
  a.Heard("robot_1", "cs1", false, 6);
  std::vector<std::string> events;
  const auto again = a.Poll(6, &events);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].robot_id, "robot_1");
  EXPECT_EQ(again[0].index, first[0].index);
  EXPECT_EQ(again[0].retry, 1u);
  EXPECT_NE(again[0].episode_id, first[0].episode_id);
  EXPECT_EQ(again[0].episode_id, first[0].episode_id + "_retry1");
  EXPECT_EQ(again[0].retry_of, first[0].episode_id) << "the retry says which episode it replaces";
  EXPECT_EQ(first[0].retry_of, "");
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("robot_0 is lost"), std::string::npos) << events[0];
  EXPECT_FALSE(a.Done());
  // The dead episode's incomplete record is not ours any more; the re-assigned one's is.
  EXPECT_FALSE(a.Finished(first[0].episode_id, false, false, "superseded", 7));
  EXPECT_TRUE(a.Finished(again[0].episode_id, true, false, "", 8));
  EXPECT_TRUE(a.Done());
  EXPECT_EQ(pool.attempts(first[0].index), 1u) << "the lost rollout is not counted";
  EXPECT_EQ(a.counts().given_back, 1u);
}

TEST(Assigner, AWorkerThatRestartsLosesItsEpisodeAndGetsItBack) {
  EpisodePool pool(Homes(1), {});
  Assigner a(&pool, Sequential(), 1);
  a.Heard("robot_0", "cs@h:100", false, 0);
  const auto first = Poll(a, 0);
  ASSERT_EQ(first.size(), 1u);
  a.Started("robot_0", first[0].episode_id, 0.5);
  a.Heard("robot_0", "cs@h:200", false, 2);  // a new process: its world was reset
  std::vector<std::string> events;
  const auto again = a.Poll(2, &events);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].robot_id, "robot_0");
  EXPECT_EQ(again[0].retry, 1u);
  EXPECT_EQ(again[0].retry_of, first[0].episode_id);
  ASSERT_FALSE(events.empty());
  EXPECT_NE(events[0].find("another process"), std::string::npos) << events[0];
  // Lost again: the second retry still names the first hand-out, so a late verdict of any
  // earlier attempt is known to be replaced.
  a.Started("robot_0", again[0].episode_id, 2.5);
  a.Heard("robot_0", "cs@h:300", false, 4);
  const auto third = a.Poll(4, &events);
  ASSERT_EQ(third.size(), 1u);
  EXPECT_EQ(third[0].retry, 2u);
  EXPECT_EQ(third[0].episode_id, first[0].episode_id + "_retry2");
  EXPECT_EQ(third[0].retry_of, first[0].episode_id);
}

TEST(Assigner, AnAssignmentNotStartedInTimeIsSentAgainWithTheSameId) {
  EpisodePool pool(Homes(1), {});
  Assigner a(&pool, Sequential(), 1);
  a.Heard("robot_0", "cs", false, 0);
  const auto first = Poll(a, 0);
  ASSERT_EQ(first.size(), 1u);
  a.Heard("robot_0", "cs", false, 9);
  EXPECT_TRUE(Poll(a, 9).empty());
  a.Heard("robot_0", "cs", false, 11);
  const auto again = Poll(a, 11);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_TRUE(again[0].resend);
  EXPECT_EQ(again[0].episode_id, first[0].episode_id);
  a.Started("robot_0", first[0].episode_id, 12);
  a.Heard("robot_0", "cs", false, 25);
  EXPECT_TRUE(Poll(a, 25).empty()) << "started: not sent again";
  EXPECT_EQ(a.counts().resent, 1u);
}

TEST(Assigner, AnEpisodeGivenBackTooOftenIsDropped) {
  EpisodePool pool(Homes(1), {});
  auto o = Sequential();
  o.max_retries = 1;
  Assigner a(&pool, o, 1);
  double t = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    a.Heard("robot_0", "cs" + std::to_string(attempt), false, t);
    const auto out = Poll(a, t);
    ASSERT_EQ(out.size(), 1u) << attempt;
    a.Started("robot_0", out[0].episode_id, t);
    ASSERT_TRUE(a.Finished(out[0].episode_id, false, false, "no verdict", t + 1));
    t += 2;
  }
  std::vector<std::string> events;
  EXPECT_TRUE(a.Poll(t, &events).empty());
  ASSERT_FALSE(events.empty());
  EXPECT_NE(events.back().find("dropped after 2 attempts"), std::string::npos) << events.back();
  EXPECT_EQ(a.counts().dropped, 1u);
  EXPECT_TRUE(a.Done()) << "nothing more to hand out";
}

TEST(Assigner, DrawnEpisodesFavourFailuresAndStopAtTheBudget) {
  EpisodePool pool(Homes(2), {Sampling::kDdaft, 0.1});
  for (int k = 0; k < 5; ++k) pool.Record(0, true);  // home 10 always solved
  pool.Record(1, false);                               // home 11 never
  AssignerOptions o = Sequential();
  o.sequential = false;
  o.max_rollouts = 20;
  Assigner a(&pool, o, 7);
  a.Heard("robot_0", "cs", false, 0);
  std::set<std::string> ids;
  int hard = 0;
  for (int k = 0; k < 20; ++k) {
    const auto out = Poll(a, k);
    ASSERT_EQ(out.size(), 1u) << k;
    hard += out[0].index == 1;
    EXPECT_TRUE(ids.insert(out[0].episode_id).second) << "ids are unique: " << out[0].episode_id;
    a.Heard("robot_0", "cs", false, k + 0.5);
    a.Started("robot_0", out[0].episode_id, k + 0.5);
    a.Finished(out[0].episode_id, true, out[0].index == 0, "", k + 0.9);
  }
  EXPECT_GE(hard, 17) << "p(hard) = 1 / (1 + e^-10) with tau 0.1";
  EXPECT_TRUE(Poll(a, 21).empty());
  EXPECT_TRUE(a.Done());
}

// A restarted trainer resumes from Save(): the drawn stream goes on where it was (the same
// episodes a trainer that never stopped would have drawn), ids are not used again, the held
// episode is still held and its record still counts, a queued retry is still first.
TEST(Assigner, RestoredFromItsSavedStateItGoesOnAsIfItHadNeverStopped) {
  AssignerOptions o;
  o.run_id = "run";
  o.max_rollouts = 8;
  EpisodePool pool_a(Homes(5), {}), pool_b(Homes(5), {});
  Assigner never_stopped(&pool_a, o, 7);
  Assigner first_life(&pool_b, o, 7);
  never_stopped.Heard("robot_0", "cs@h:1", false, 0);
  never_stopped.Heard("robot_1", "cs@h:2", false, 0);
  first_life.Heard("robot_0", "cs@h:1", false, 0);
  first_life.Heard("robot_1", "cs@h:2", false, 0);
  const auto a0 = Poll(never_stopped, 0), b0 = Poll(first_life, 0);
  ASSERT_EQ(a0.size(), 2u);
  ASSERT_EQ(b0.size(), 2u);
  // robot_0 finishes; robot_1 is lost after starting, its episode queued for a retry.
  for (auto* x : {&never_stopped, &first_life}) {
    x->Started("robot_0", a0[0].episode_id, 1);
    x->Started("robot_1", a0[1].episode_id, 1);
    EXPECT_TRUE(x->Finished(a0[0].episode_id, true, false, "", 2));
    x->Heard("robot_0", "cs@h:1", false, 2);
    x->Heard("robot_1", "cs@h:2b", false, 2);  // restarted: its episode goes back
  }
  const auto a1 = Poll(never_stopped, 3), b1 = Poll(first_life, 3);
  ASSERT_EQ(a1.size(), 2u);
  ASSERT_EQ(b1.size(), 2u);
  // The first life ends here; the second starts from what it saved, at another clock.
  const records::AssignerState saved = first_life.Save();
  for (size_t i = 0; i < pool_b.size(); ++i) {
    EXPECT_EQ(pool_b.attempts(i), pool_a.attempts(i));
  }
  Assigner second_life(&pool_b, o, 999);  // its own seed does not matter: the stream is restored
  std::string error;
  ASSERT_TRUE(second_life.Restore(saved, 100, &error)) << error;
  EXPECT_EQ(second_life.counts().handed_out, never_stopped.counts().handed_out);
  EXPECT_EQ(second_life.counts().in_flight, 2u);
  EXPECT_EQ(second_life.HolderOf(a1[0].episode_id), never_stopped.HolderOf(a1[0].episode_id));
  // Both finish what they hold, and both then hand out the same next episodes under the same ids.
  std::set<std::string> used;
  for (const auto& h : a0) used.insert(h.episode_id);
  for (const auto& h : a1) used.insert(h.episode_id);
  for (const auto& h : a1) {
    EXPECT_TRUE(never_stopped.Finished(h.episode_id, true, true, "", 4));
    EXPECT_TRUE(second_life.Finished(h.episode_id, true, true, "", 101));
  }
  for (const char* r : {"robot_0", "robot_1"}) {
    never_stopped.Heard(r, std::string("cs@h:") + (r[6] == '0' ? "1" : "2b"), false, 4);
    second_life.Heard(r, std::string("cs@h:") + (r[6] == '0' ? "1" : "2b"), false, 101);
  }
  const auto a2 = Poll(never_stopped, 5), b2 = Poll(second_life, 102);
  ASSERT_EQ(a2.size(), b2.size());
  for (size_t i = 0; i < a2.size(); ++i) {
    EXPECT_EQ(b2[i].episode_id, a2[i].episode_id);
    EXPECT_EQ(b2[i].index, a2[i].index);
    EXPECT_FALSE(used.count(b2[i].episode_id)) << b2[i].episode_id << " was used before the restart";
  }
  // A state that does not fit the pool is refused, naming why.
  records::AssignerState bad = saved;
  bad.mutable_held(0)->set_index(99);
  Assigner third(&pool_b, o, 1);
  EXPECT_FALSE(third.Restore(bad, 0, &error));
  EXPECT_NE(error.find("does not fit the pool"), std::string::npos) << error;
  bad = saved;
  bad.set_rng("not a stream");
  EXPECT_FALSE(third.Restore(bad, 0, &error));
  EXPECT_NE(error.find("random stream"), std::string::npos) << error;
}

// A trainer that did not run (SIGSTOP, starvation) does not hold its own silence against the
// workers: after a 30 s gap in its polls, a worker heard just before is not lost, and its episode
// is neither sent again nor given back.
TEST(Assigner, ItsOwnStallIsNotAWorkersSilence) {
  EpisodePool pool(Homes(2), {});
  AssignerOptions o = Sequential();
  o.stall_s = 2;
  Assigner a(&pool, o, 1);
  a.Heard("robot_0", "cs@h:1", false, 0);
  const auto out = Poll(a, 0);
  ASSERT_EQ(out.size(), 1u);
  a.Started("robot_0", out[0].episode_id, 0.5);
  for (double t = 0.2; t < 1.1; t += 0.2) EXPECT_TRUE(Poll(a, t).empty());
  std::vector<std::string> events;
  EXPECT_TRUE(a.Poll(31, &events).empty());
  EXPECT_EQ(a.HolderOf(out[0].episode_id), "robot_0");
  EXPECT_EQ(a.counts().given_back, 0u);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("did not run for 30 s"), std::string::npos) << events[0];
  // Its clock went on from the gap: the worker, now silent in the trainer's own time, is lost.
  EXPECT_TRUE(Poll(a, 33).empty());
  EXPECT_TRUE(Poll(a, 35).empty());
  Poll(a, 36.5);
  EXPECT_EQ(a.counts().given_back, 1u) << "silent 5 s after the stall, in time the trainer ran";
}

}  // namespace
}  // namespace mnemo::trainer
