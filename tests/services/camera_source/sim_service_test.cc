// The simulated robot's state machine without DDS: what it publishes, in which order, and when it
// waits for the memory; how it answers a malformed or stale action. Also the back-pressure wait
// on the memory's acknowledgments.
#include "sim_service.h"

#include <thread>

#include <gtest/gtest.h>

#include "memory_ack_wait.h"

namespace mnemo::camera_source {
namespace {

class FakePort : public SimPort {
 public:
  void PublishFrame(const SimFrame& f, const std::string& episode) override { Log("frame " + std::to_string(f.seq) + " " + episode); }
  bool WaitForMemory(const std::string& episode, uint64_t frame_seq, bool any_frame) override {
    Log("wait " + episode + (any_frame ? " any" : " " + std::to_string(frame_seq)));
    return true;
  }
  void PublishRobotState(const msg::RobotState& s) override { Log("state " + std::to_string(s.last_frame_seq())); }
  void PublishGroundTruth(const msg::GroundTruth&) override { Log("truth"); }
  void PublishMap(const msg::StaticMap& m) override { Log("map " + m.episode_id()); }
  void PublishResult(const msg::ActionResult& r) override {
    results.push_back(r);
    Log("result " + r.action_id());
  }
  void PublishStepFeedback(const msg::StepFeedback& f) override { Log("step_feedback " + f.action_id()); }
  void PublishTaskFeedback(const msg::TaskFeedback& f) override { Log("task_feedback " + f.task_id()); }
  void Log(const std::string& line) { events.push_back(line); }
  std::vector<std::string> events;
  std::vector<msg::ActionResult> results;
};

config::CameraSourceConfig Config() {
  config::CameraSourceConfig c;
  c.mutable_sim()->set_home_seed(3);
  return c;
}

msg::Action Navigate(const std::string& episode, const std::string& id, const std::string& target) {
  msg::Action a;
  a.robot_id("robot_0");
  a.episode_id(episode);
  a.action_id(id);
  msg::SkillCall c;
  c.skill(msg::SKILL_NAVIGATE);
  c.args({target});
  a.calls({c});
  return a;
}

TEST(SimService, ARobotSwitchedOnShowsItsMapThenItsFirstViewThenItsStateOnceTheMemoryHasIt) {
  ServiceContext ctx;
  FakePort port;
  SimService sim(Config(), ctx, port);
  sim.Start();
  const std::vector<std::string> want = {"map episode_0", "wait episode_0 any", "frame 0 episode_0", "wait episode_0 0",
                                         "state 0", "truth"};
  EXPECT_EQ(port.events, want);
}

TEST(SimService, AStepsResultFollowsItsLastFrameOnceTheMemoryConsumedIt) {
  ServiceContext ctx;
  FakePort port;
  config::CameraSourceConfig c = Config();
  c.mutable_sim()->set_publish_ground_truth(false);
  SimService sim(c, ctx, port);
  sim.Start();
  port.events.clear();
  msg::EpisodeAssignment as;
  as.robot_id("robot_0");
  as.episode_id("ep_1");
  as.home_seed(3);
  sim.OnAssignment(as);
  ASSERT_GE(port.events.size(), 3u);
  EXPECT_EQ(port.events[0], "map ep_1");
  ASSERT_EQ(port.events[2].rfind("frame ", 0), 0u);
  const uint64_t first = std::stoull(port.events[2].substr(6));  // the episode's first view
  port.events.clear();
  // A counter top of home 3 (the world's ids are the static map's: the planner names them too).
  sim.OnAction(Navigate("ep_1", "t/0", "counter_top_1"));
  ASSERT_EQ(port.results.size(), 1u);
  const auto& r = port.results[0];
  EXPECT_EQ(r.episode_id(), "ep_1");
  EXPECT_TRUE(r.success()) << r.failure_reason();
  const size_t n = port.events.size();
  ASSERT_GE(n, 4u);
  // ... frames, each after its back-pressure wait (at most 2 in flight) ...
  EXPECT_EQ(port.events[n - 4], "wait ep_1 " + std::to_string(sim.last_frame_seq()));
  EXPECT_EQ(port.events[n - 3], "state " + std::to_string(sim.last_frame_seq()));
  EXPECT_EQ(port.events[n - 2], "result t/0");
  EXPECT_EQ(port.events[n - 1], "step_feedback t/0");
  EXPECT_EQ(r.last_frame_seq(), sim.last_frame_seq());
  for (size_t k = 0; k + 1 < n; ++k) {
    if (port.events[k + 1].rfind("frame ", 0) != 0) continue;
    const uint64_t seq = std::stoull(port.events[k + 1].substr(6));
    EXPECT_EQ(port.events[k], seq < first + 2 ? "wait ep_1 any" : "wait ep_1 " + std::to_string(seq - 2)) << k;
  }
}

TEST(SimService, AMalformedOrStaleActionIsAnsweredAsFailedUnderItsOwnEpisode) {
  ServiceContext ctx;
  FakePort port;
  SimService sim(Config(), ctx, port);
  sim.Start();
  msg::Action bad = Navigate("episode_0", "t/0", "counter_top_1");
  bad.calls()[0].skill(static_cast<msg::Skill>(99));
  sim.OnAction(bad);
  sim.OnAction(Navigate("ep_old", "t/1", "counter_top_1"));
  ASSERT_EQ(port.results.size(), 2u);
  EXPECT_FALSE(port.results[0].success());
  EXPECT_EQ(port.results[0].cause(), msg::CAUSE_BAD_CALL);
  EXPECT_NE(port.results[0].failure_reason().find("unknown skill value 99"), std::string::npos);
  EXPECT_EQ(port.results[1].episode_id(), "ep_old");
  EXPECT_NE(port.results[1].failure_reason().find("not the current one"), std::string::npos);
  EXPECT_EQ(ctx.counters().Get("inputs_rejected").load(), 2);
}

TEST(SimService, ATaskWithoutGoalsIsRefused) {
  ServiceContext ctx;
  FakePort port;
  SimService sim(Config(), ctx, port);
  msg::Task t;
  t.task_id("task_1");
  sim.OnTask(t);
  EXPECT_EQ(ctx.counters().Get("inputs_rejected").load(), 1);
  EXPECT_NE(ctx.last_error().find("no goal predicates"), std::string::npos);
}

TEST(FrameSlot, AFrameWaitsForAllButInFlightOfTheEarlierOnes) {
  EXPECT_TRUE(SlotFor(10, 10, 2).any_frame);
  EXPECT_TRUE(SlotFor(11, 10, 2).any_frame);
  EXPECT_FALSE(SlotFor(12, 10, 2).any_frame);
  EXPECT_EQ(SlotFor(12, 10, 2).frame_seq, 10u);
}

TEST(MemoryAckWait, AnAckFromAnotherThreadEndsTheWaitAndAnAssignmentCutsIt) {
  MemoryAckWait w;
  bool silent = false;
  EXPECT_EQ(w.Wait("ep_1", 3, false, std::chrono::milliseconds(10), &silent), MemoryAckWait::Result::kTimedOut);
  EXPECT_TRUE(silent);
  std::thread acker([&] {
    w.OnAck("ep_1", 2);
    w.OnAck("ep_1", 3);
  });
  EXPECT_EQ(w.Wait("ep_1", 3, false, std::chrono::seconds(30), &silent), MemoryAckWait::Result::kAcked);
  acker.join();
  EXPECT_EQ(w.Wait("ep_2", 0, true, std::chrono::milliseconds(10), &silent), MemoryAckWait::Result::kTimedOut);
  EXPECT_TRUE(silent);  // heard nothing new during this wait
  w.AssignmentArrived();
  EXPECT_EQ(w.Wait("ep_2", 0, true, std::chrono::seconds(30), &silent), MemoryAckWait::Result::kCut);
  w.AssignmentTaken();
  w.OnAck("ep_2", 0);
  EXPECT_EQ(w.Wait("ep_2", 0, true, std::chrono::seconds(30), &silent), MemoryAckWait::Result::kAcked);
}

}  // namespace
}  // namespace mnemo::camera_source
