// The memory service's state machine without DDS: the order its inputs may come in (a frame before
// its map, a result before its action, detections on their own topic), the acknowledgment every
// consumed input publishes, and what it counts.
#include "memory_service.h"

#include <gtest/gtest.h>

#include "dds/convert.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"

namespace mnemo::memory {
namespace {

class FakePort : public MemoryPort {
 public:
  void PublishUpdate(const msg::MemoryUpdate& u) override { updates.push_back(u); }
  void PublishState(const msg::MemoryState& s) override { states.push_back(s); }
  bool DetectorPresent() const override { return detector; }
  double Now() const override { return now; }
  std::vector<msg::MemoryUpdate> updates;
  std::vector<msg::MemoryState> states;
  bool detector = false;
  double now = 100.0;
};

constexpr int kW = 160, kH = 120;

msg::StaticMap Map(const std::string& robot, const std::string& episode) {
  msg::StaticMap m;
  m.robot_id(robot);
  m.episode_id(episode);
  return m;
}

// A frame with the camera at the world origin (optical axes), a wall 3 m away and, unless
// `with_mask` is false, a detected cup 1.5 m away at the image centre.
msg::Frame Frame(const std::string& robot, const std::string& episode, uint64_t seq, bool with_mask = true) {
  msg::Frame f;
  f.robot_id(robot);
  f.episode_id(episode);
  f.seq(seq);
  f.world_T_camera(dds::ToMsg(Eigen::Isometry3d::Identity()));
  msg::CameraIntrinsics k;
  k.width(kW);
  k.height(kH);
  k.fx(100);
  k.fy(100);
  k.cx(79.5);
  k.cy(59.5);
  k.depth_scale(0.001);
  f.intrinsics(k);
  std::vector<uint16_t> depth(kW * kH, 3000), mask(kW * kH, 0);
  for (int v = 50; v <= 70; ++v) {
    for (int u = 70; u <= 90; ++u) {
      depth[v * kW + u] = 1500;
      mask[v * kW + u] = 1;
    }
  }
  auto bytes = [](const std::vector<uint16_t>& img) {
    const auto* b = reinterpret_cast<const uint8_t*>(img.data());
    return std::vector<uint8_t>(b, b + img.size() * 2);
  };
  f.depth(bytes(depth));
  if (with_mask) {
    f.mask(bytes(mask));
    msg::Detection d;
    d.label("Cup");
    d.score(0.9f);
    d.u_min(70);
    d.v_min(50);
    d.u_max(90);
    d.v_max(70);
    d.mask_value(1);
    f.detections({d});
  }
  return f;
}

msg::Action Action(const std::string& robot, const std::string& episode, const std::string& id) {
  msg::Action a;
  a.robot_id(robot);
  a.episode_id(episode);
  a.action_id(id);
  msg::SkillCall c;
  c.skill(msg::SKILL_NAVIGATE);
  c.args({"counter_1"});
  a.calls({c});
  return a;
}

msg::ActionResult Result(const std::string& robot, const std::string& episode, const std::string& id) {
  msg::ActionResult r;
  r.robot_id(robot);
  r.episode_id(episode);
  r.action_id(id);
  r.success(true);
  r.calls_executed(1);
  return r;
}

class MemoryServiceTest : public ::testing::Test {
 protected:
  void Make(const config::MemoryConfig& c = {}) {
    std::string error;
    service_ = MemoryService::Create(c, ctx_, port_, &error);
    ASSERT_TRUE(service_) << error;
  }
  int64_t Count(const std::string& name) { return ctx_.counters().Get(name).load(); }
  ServiceContext ctx_;
  FakePort port_;
  std::unique_ptr<MemoryService> service_;
};

TEST_F(MemoryServiceTest, AFrameThatOvertakesItsMapIsAppliedWhenTheMapComes) {
  Make();
  service_->OnFrame(Frame("robot_0", "ep_1", 1));
  EXPECT_TRUE(port_.states.empty());  // no episode yet: nothing to acknowledge
  EXPECT_EQ(Count("frames_before_map"), 1);
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  ASSERT_FALSE(port_.states.empty());
  EXPECT_EQ(port_.states.back().frame_seq(), 1u);
  ASSERT_EQ(port_.updates.size(), 1u);
  EXPECT_NE(port_.updates[0].text().find("Cup"), std::string::npos) << port_.updates[0].text();
  EXPECT_EQ(Count("frames"), 1);
}

// follow_policy: the trainer's policy carries what the robot's checks taught it about its labels
// (here: "Cup" entities were mugs, 20 times of 20). From the next frame on the memory adds what a
// "Cup" detection turns out to be; a replayed older version and a payload that does not parse are
// refused, counted, and the last good model kept.
TEST_F(MemoryServiceTest, AFollowedPolicysLabelModelDecidesWhatTheNextFramesAdd) {
  config::MemoryConfig c;
  c.set_follow_policy(true);
  Make(c);
  const auto policy = [](uint32_t version, bool garbage) {
    planning::LearnedLikelihood model;
    for (int k = 0; k < 20; ++k) {
      model.labels().ObserveCheck("Cup", false);
      model.labels().ObserveTruth("Cup", "Mug");
    }
    records::LikelihoodModel proto;
    model.ToProto(&proto);
    std::string bytes = garbage ? std::string("not a policy") : proto.SerializeAsString();
    msg::PolicyUpdate u;
    u.version(version);
    u.model("likelihood");
    u.format("mnemo.records.LikelihoodModel");
    u.payload(std::vector<uint8_t>(bytes.begin(), bytes.end()));
    return u;
  };
  const auto added = [&](const std::string& episode) {
    port_.updates.clear();
    service_->OnStaticMap(Map("robot_0", episode));
    service_->OnFrame(Frame("robot_0", episode, 1));
    return port_.updates.empty() ? std::string() : port_.updates.back().text();
  };
  EXPECT_NE(added("ep_1").find("Cup"), std::string::npos);
  service_->OnPolicy(policy(2, false), "trainer_writer");
  EXPECT_EQ(Count("policy_version"), 2);
  const std::string after = added("ep_2");
  EXPECT_NE(after.find("Mug"), std::string::npos) << after;
  EXPECT_EQ(after.find("Cup"), std::string::npos) << after;
  service_->OnPolicy(policy(1, false), "trainer_writer");  // a replay
  service_->OnPolicy(policy(3, true), "trainer_writer");
  EXPECT_EQ(Count("policies_rejected"), 2);
  EXPECT_EQ(Count("policy_version"), 2);
  EXPECT_NE(added("ep_3").find("Mug"), std::string::npos);
}

TEST_F(MemoryServiceTest, FramesOfAnotherEpisodeThanTheMapsAreNotApplied) {
  Make();
  for (uint64_t s = 1; s <= MemoryService::kMaxEarlyFrames + 2; ++s) service_->OnFrame(Frame("robot_0", "ep_0", s));
  EXPECT_EQ(Count("frames_dropped"), 2);  // only the newest kMaxEarlyFrames wait
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  EXPECT_EQ(Count("frames"), 0);
  EXPECT_EQ(port_.states.back().frame_seq(), 0u);
}

TEST_F(MemoryServiceTest, AGapInFrameNumbersIsCountedAsFramesLost) {
  Make();
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  service_->OnFrame(Frame("robot_0", "ep_1", 1));
  service_->OnFrame(Frame("robot_0", "ep_1", 5));
  EXPECT_EQ(Count("frames_lost"), 3);
  EXPECT_EQ(port_.states.back().frame_seq(), 5u);
}

TEST_F(MemoryServiceTest, AResultBeforeItsActionIsAppliedWhenTheActionComes) {
  Make();
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  const size_t before = port_.states.size();
  service_->OnResult(Result("robot_0", "ep_1", "t/0"));
  EXPECT_EQ(port_.states.size(), before);  // held: its action may still be on its way
  service_->OnAction(Action("robot_0", "ep_1", "t/0"));
  ASSERT_EQ(port_.states.size(), before + 1);
  EXPECT_EQ(port_.states.back().last_action_id(), "t/0");
  // A result of another episode's action changes nothing.
  service_->OnAction(Action("robot_0", "ep_0", "t/1"));
  service_->OnResult(Result("robot_0", "ep_0", "t/1"));
  EXPECT_EQ(port_.states.size(), before + 1);
}

TEST_F(MemoryServiceTest, AFrameWithoutDetectionsIsConsumedAtOnceWhenNoDetectorCanSendThem) {
  Make();
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  service_->OnFrame(Frame("robot_0", "ep_1", 1, /*with_mask=*/false));
  EXPECT_EQ(port_.states.back().frame_seq(), 1u);
  EXPECT_EQ(Count("frames_without_detections"), 1);
  EXPECT_TRUE(port_.updates.empty());
}

TEST_F(MemoryServiceTest, AFrameWaitsForTheDetectorsDetectionsAndIsAppliedWithThem) {
  Make();
  port_.detector = true;
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  const size_t before = port_.states.size();
  service_->OnFrame(Frame("robot_0", "ep_1", 1, false));
  EXPECT_EQ(port_.states.size(), before);  // not acknowledged while its detections may come
  msg::Detections d;
  d.robot_id("robot_0");
  d.episode_id("ep_1");
  d.frame_seq(1);
  d.width(kW);
  d.height(kH);
  service_->OnDetections(d);
  ASSERT_EQ(port_.states.size(), before + 1);
  EXPECT_EQ(port_.states.back().frame_seq(), 1u);
  EXPECT_EQ(Count("frames_with_joined_detections"), 1);
  // Detections of an episode this memory has no map for join nothing.
  d.episode_id("ep_9");
  service_->OnDetections(d);
  EXPECT_EQ(Count("detections_without_frame"), 1);
}

TEST_F(MemoryServiceTest, AFrameWhoseDetectionsNeverComeIsConsumedWhenItsWaitRunsOut) {
  config::MemoryConfig c;
  c.set_detections_wait_s(1.0);
  Make(c);
  port_.detector = true;
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  service_->OnFrame(Frame("robot_0", "ep_1", 1, false));
  service_->Tick();
  EXPECT_EQ(port_.states.back().frame_seq(), 0u);
  port_.now += 1.5;
  service_->Tick();
  EXPECT_EQ(port_.states.back().frame_seq(), 1u);
  EXPECT_EQ(Count("frames_without_detections"), 1);
}

TEST_F(MemoryServiceTest, RobotsPastMaxRobotsAndRobotsOfOtherWorkersAreRefused) {
  config::MemoryConfig c;
  c.set_max_robots(1);
  c.set_robots("robot_0,robot_1");
  Make(c);
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  service_->OnFrame(Frame("robot_0", "ep_1", 1));  // a live episode: never evicted
  service_->OnStaticMap(Map("robot_1", "ep_2"));
  service_->OnStaticMap(Map("robot_7", "ep_3"));
  EXPECT_EQ(service_->robots(), 1u);
  EXPECT_EQ(Count("robots_refused"), 1);
  EXPECT_EQ(Count("other_robots_skipped"), 1);
  EXPECT_EQ(Count("tenants_evicted"), 0);
  EXPECT_NE(ctx_.last_error().find("max_robots=1"), std::string::npos) << ctx_.last_error();
}

// 2000 ghost maps once filled max_robots and locked robot_0 out. A tenant that holds only a map
// (no frame followed) makes room, the stalest first; robots with frames keep theirs.
TEST_F(MemoryServiceTest, GhostMapsPastMaxRobotsMakeRoomForARealRobotAndNeverCostALiveOne) {
  config::MemoryConfig c;
  c.set_max_robots(3);
  Make(c);
  service_->OnStaticMap(Map("robot_live", "ep_0"));
  service_->OnFrame(Frame("robot_live", "ep_0", 1));
  for (int k = 0; k < 2000; ++k) service_->OnStaticMap(Map("ghost_" + std::to_string(k), "ep_g"));
  EXPECT_EQ(service_->robots(), 3u);
  EXPECT_EQ(Count("robots_refused"), 0);
  EXPECT_EQ(Count("tenants_evicted"), 1998);
  service_->OnStaticMap(Map("robot_0", "ep_1"));
  service_->OnFrame(Frame("robot_0", "ep_1", 1));
  EXPECT_EQ(Count("frames"), 2) << "robot_0 was served";
  // Both live robots are kept; a ghost takes the one slot left.
  service_->OnStaticMap(Map("ghost_x", "ep_g"));
  service_->OnFrame(Frame("robot_live", "ep_0", 2));
  service_->OnFrame(Frame("robot_0", "ep_1", 2));
  EXPECT_EQ(Count("frames"), 4);
  EXPECT_EQ(Count("frames_before_map"), 0) << "a live robot lost its tenant (and its map)";
}

}  // namespace
}  // namespace mnemo::memory
