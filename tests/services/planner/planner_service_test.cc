// The planner service's state machine without DDS: when a task starts (its episode's map, the
// robot's pose, its policy), when the next step is planned (the memory acknowledged the last), and
// which policy updates it takes. Also the pure conversions of planner_msg.
#include "planner_service.h"

#include <gtest/gtest.h>

#include "dds/convert.h"
#include "planner_msg.h"

namespace mnemo::planner {
namespace {

class FakePort : public PlannerPort {
 public:
  void PublishAction(const msg::Action& a) override { actions.push_back(a); }
  void PublishStatus(const msg::TaskStatus& s) override { statuses.push_back(s); }
  std::vector<msg::Action> actions;
  std::vector<msg::TaskStatus> statuses;
};

// A 4 m x 4 m free room (origin at (-2, -2)) with one counter top near its middle.
msg::StaticMap Map(const std::string& episode) {
  msg::StaticMap m;
  m.robot_id("robot_0");
  m.episode_id(episode);
  msg::Room r;
  r.id("room_0");
  r.type(msg::ROOM_KITCHEN);
  m.rooms({r});
  msg::Furniture f;
  f.id("counter_top_1");
  f.type("CounterTop");
  f.room_id("room_0");
  f.center(dds::ToMsg(Eigen::Vector3d(1.0, 0.0, 0.45)));
  f.size(dds::ToMsg(Eigen::Vector3d(0.6, 0.6, 0.9)));
  f.receptacle(true);
  m.furniture({f});
  msg::OccupancyGrid g;
  g.resolution_m(0.1);
  msg::Vector2 origin;
  origin.x(-2);
  origin.y(-2);
  g.origin(origin);
  g.width(40);
  g.height(40);
  g.cells(std::vector<uint8_t>(40 * 40, 0));
  m.grid(g);
  return m;
}

msg::RobotState Robot(const std::string& episode, uint64_t last_frame_seq, uint32_t sim_steps = 0) {
  msg::RobotState r;
  r.robot_id("robot_0");
  r.episode_id(episode);
  r.world_T_base(dds::ToMsg(Eigen::Isometry3d::Identity()));
  r.last_frame_seq(last_frame_seq);
  r.sim_steps(sim_steps);
  return r;
}

msg::MemoryState Memory(const std::string& episode, uint64_t frame_seq, const std::string& last_action = "",
                        uint64_t version = 1) {
  msg::MemoryState s;
  s.robot_id("robot_0");
  s.episode_id(episode);
  s.frame_seq(frame_seq);
  s.last_action_id(last_action);
  s.version(version);
  return s;
}

msg::Task Task(const std::string& episode, const std::string& predicate = "found", uint32_t min_policy = 0) {
  msg::Task t;
  t.robot_id("robot_0");
  t.episode_id(episode);
  t.task_id("task_1");
  t.instruction("Find a cup.");
  msg::GoalPredicate g;
  g.predicate(predicate);
  g.subject("Cup");
  t.goals({g});
  t.min_policy_version(min_policy);
  return t;
}

msg::PolicyUpdate Policy(uint32_t version) {
  msg::PolicyUpdate u;
  u.model("likelihood");
  u.format("mnemo.records.LikelihoodModel");
  u.version(version);
  records::LikelihoodModel model;
  planning::LearnedLikelihood().ToProto(&model);
  const std::string bytes = model.SerializeAsString();
  u.payload(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return u;
}

class PlannerServiceTest : public ::testing::Test {
 protected:
  void Make(config::PlannerConfig c = {}) {
    std::string error;
    service_ = PlannerService::Create(c, ctx_, port_, &error);
    ASSERT_TRUE(service_) << error;
  }
  int64_t Count(const std::string& name) { return ctx_.counters().Get(name).load(); }
  ServiceContext ctx_;
  FakePort port_;
  std::unique_ptr<PlannerService> service_;
};

TEST_F(PlannerServiceTest, ATaskStartsOnceItsMapAndPoseAreInAndPlansWhenTheMemoryHasTheFirstView) {
  Make();
  service_->OnTask(Task("ep_1"));
  EXPECT_TRUE(port_.statuses.empty());  // no map yet: pending
  service_->OnMap(Map("ep_1"));
  EXPECT_TRUE(port_.statuses.empty());  // nor the robot's pose in this episode
  service_->OnRobot(Robot("ep_1", 1));
  ASSERT_EQ(port_.statuses.size(), 1u);
  EXPECT_EQ(port_.statuses[0].state(), msg::TASK_RUNNING);
  EXPECT_TRUE(port_.actions.empty());  // the memory has not consumed frame 1
  service_->OnMemory(Memory("ep_1", 1), false);
  ASSERT_EQ(port_.actions.size(), 1u);
  EXPECT_EQ(port_.actions[0].action_id(), "task_1/0");
  EXPECT_EQ(port_.actions[0].episode_id(), "ep_1");
  EXPECT_FALSE(port_.actions[0].calls().empty());
  EXPECT_EQ(Count("memory_wait_timeouts"), 0);
}

TEST_F(PlannerServiceTest, TheNextStepWaitsForTheMemoryToHaveAppliedTheResult) {
  Make();
  service_->OnMap(Map("ep_1"));
  service_->OnRobot(Robot("ep_1", 1));
  service_->OnMemory(Memory("ep_1", 1), false);
  service_->OnTask(Task("ep_1"));
  ASSERT_EQ(port_.actions.size(), 1u);
  msg::ActionResult r;
  r.robot_id("robot_0");
  r.episode_id("ep_1");
  r.action_id("task_1/7");  // not the step in flight: ignored
  r.success(true);
  r.calls_executed(static_cast<uint32_t>(port_.actions[0].calls().size()));
  r.last_frame_seq(3);
  r.sim_steps(2);
  service_->OnResult(r);
  r.action_id("task_1/0");
  service_->OnResult(r);
  service_->OnRobot(Robot("ep_1", 3, 2));
  EXPECT_EQ(port_.actions.size(), 1u);
  service_->OnMemory(Memory("ep_1", 3, "", 2), false);  // frames in, the result not yet applied
  EXPECT_EQ(port_.actions.size(), 1u);
  service_->OnMemory(Memory("ep_1", 3, "task_1/0", 3), false);
  ASSERT_EQ(port_.actions.size(), 2u);
  EXPECT_EQ(port_.actions[1].action_id(), "task_1/1");
}

TEST_F(PlannerServiceTest, AMemoryStateThatOvertakesItsMapIsKeptForIt) {
  Make();
  service_->OnMemory(Memory("ep_1", 1), false);  // before the map of ep_1
  service_->OnMap(Map("ep_1"));
  service_->OnRobot(Robot("ep_1", 1));
  service_->OnTask(Task("ep_1"));
  EXPECT_EQ(port_.actions.size(), 1u);
}

TEST_F(PlannerServiceTest, AnUnsupportedGoalIsRejectedAndNothingStarts) {
  Make();
  service_->OnMap(Map("ep_1"));
  service_->OnRobot(Robot("ep_1", 1));
  service_->OnTask(Task("ep_1", "under"));
  EXPECT_TRUE(port_.statuses.empty());
  EXPECT_EQ(Count("inputs_rejected"), 1);
  EXPECT_NE(ctx_.last_error().find("'under' is not supported"), std::string::npos) << ctx_.last_error();
}

TEST_F(PlannerServiceTest, AnOlderPolicyFromTheSameTrainerIsAReplayAndANewTrainerCountsAgain) {
  config::PlannerConfig c;
  c.set_likelihood("learned");
  Make(c);
  ASSERT_TRUE(service_->follows_policy());
  service_->OnPolicy(Policy(3), "trainer_a");
  EXPECT_EQ(service_->policy_version(), 3u);
  service_->OnPolicy(Policy(3), "trainer_a");  // seen again: ignored
  EXPECT_EQ(Count("inputs_rejected"), 0);
  service_->OnPolicy(Policy(2), "trainer_a");
  EXPECT_EQ(Count("inputs_rejected"), 1);
  EXPECT_EQ(service_->policy_version(), 3u);
  service_->OnPolicy(Policy(1), "trainer_b");  // a restarted trainer: its own count
  EXPECT_EQ(service_->policy_version(), 1u);
  msg::PolicyUpdate bad = Policy(4);
  bad.payload({0xff, 0xff, 0xff});
  service_->OnPolicy(bad, "trainer_b");
  EXPECT_EQ(Count("inputs_rejected"), 2);
  EXPECT_EQ(service_->policy_version(), 1u);
}

TEST_F(PlannerServiceTest, ATaskForANewerPolicyWaitsForIt) {
  config::PlannerConfig c;
  c.set_likelihood("learned");
  c.set_policy_wait_s(600);
  Make(c);
  service_->OnMap(Map("ep_1"));
  service_->OnRobot(Robot("ep_1", 1));
  service_->OnTask(Task("ep_1", "found", 2));
  service_->Tick();
  EXPECT_TRUE(port_.statuses.empty());
  service_->OnPolicy(Policy(2), "trainer_a");
  ASSERT_EQ(port_.statuses.size(), 1u);
  service_->OnMemory(Memory("ep_1", 1), false);
  ASSERT_EQ(port_.actions.size(), 1u);
  EXPECT_EQ(port_.actions[0].policy_version(), 2u);
}

TEST(PlannerMsg, AStepIsAnActionOfItsTaskWithUnaryAtOnItsTarget) {
  Step s;
  s.calls = {{"navigate", {"counter_top_1"}}, {"pick", {"cup_2"}}};
  s.calls[0].target_position = Eigen::Vector3d(1, 2, 0);
  s.target = {{"at", {"counter_top_1"}}, {"held", {"cup_2"}}};
  s.planned_distance_m = 2.5;
  const msg::Action a = ActionOf(s, Task("ep_1"), "robot_0", "ep_1", 4, 7);
  EXPECT_EQ(a.action_id(), "task_1/4");
  EXPECT_EQ(a.step_index(), 4u);
  EXPECT_EQ(a.policy_version(), 7u);
  ASSERT_EQ(a.calls().size(), 2u);
  EXPECT_EQ(a.calls()[0].skill(), msg::SKILL_NAVIGATE);
  EXPECT_TRUE(a.calls()[0].has_target_position());
  EXPECT_FALSE(a.calls()[1].has_target_position());
  ASSERT_EQ(a.target_state().size(), 2u);
  EXPECT_EQ(a.target_state()[0].subject(), "");
  EXPECT_EQ(a.target_state()[0].target(), "counter_top_1");
  EXPECT_EQ(a.target_state()[1].subject(), "cup_2");
}

TEST(PlannerMsg, TheMemoryViewHasObjectsAndWhichReceptaclesAreOpen) {
  msg::MemoryState s = Memory("ep_1", 1);
  msg::Entity fridge, cup;
  fridge.name("fridge_1");
  fridge.is_static(true);
  fridge.state("open");
  cup.name("cup_2");
  cup.category("Cup");
  cup.state("no such state");
  msg::EntityRelation on;
  on.predicate("on");
  on.target("counter_top_1");
  cup.relations({on});
  s.entities({fridge, cup});
  const MemoryView v = MemoryViewOf(s);
  ASSERT_EQ(v.objects.size(), 1u);
  EXPECT_EQ(v.objects[0].name, "cup_2");
  EXPECT_EQ(v.objects[0].state, EntityState::kNone);
  EXPECT_EQ(v.objects[0].target, "counter_top_1");
  EXPECT_TRUE(v.open.at("fridge_1"));
}

TEST(PlannerMsg, AGridWhoseCellsAreNotWidthTimesHeightIsNamed) {
  msg::StaticMap m = Map("ep_1");
  std::string why;
  EXPECT_TRUE(CheckStaticMap(m, &why));
  m.grid().cells().pop_back();
  EXPECT_FALSE(CheckStaticMap(m, &why));
  EXPECT_EQ(why, "grid size does not match its cells");
  EXPECT_TRUE(ReceptacleMapOf(Map("ep_1"), Eigen::Vector2d::Zero())->reachable(0));
}

// Ghost maps past max_robots make room for a new robot; a robot that was given a task keeps its
// tenant (and its map) between tasks, however stale.
TEST_F(PlannerServiceTest, GhostMapsMakeRoomButARobotThatWasGivenATaskKeepsItsTenant) {
  config::PlannerConfig c;
  c.set_max_robots(2);
  Make(c);
  auto map_of = [](const std::string& robot, const std::string& episode) {
    msg::StaticMap m = Map(episode);
    m.robot_id(robot);
    return m;
  };
  service_->OnMap(map_of("robot_0", "ep_1"));
  service_->OnRobot(Robot("ep_1", 1));
  service_->OnTask(Task("ep_1"));  // robot_0 was given a task, and it started
  ASSERT_EQ(port_.statuses.size(), 1u);
  service_->OnMap(map_of("robot_0", "ep_2"));  // its next episode: between tasks, the map is all it holds
  for (int k = 0; k < 100; ++k) service_->OnMap(map_of("ghost_" + std::to_string(k), "ep_g"));
  EXPECT_EQ(Count("tenants_evicted"), 99) << "each ghost made room for the next";
  EXPECT_EQ(Count("robots_refused"), 0);
  service_->OnMap(map_of("robot_1", "ep_2"));
  EXPECT_EQ(Count("tenants_evicted"), 100) << "the new robot took a ghost's place";
  // Only robot_1 (no task yet) may go now: robot_0 was given one.
  service_->OnMap(map_of("ghost_x", "ep_g"));
  EXPECT_EQ(Count("tenants_evicted"), 101);
  service_->OnMap(map_of("ghost_y", "ep_g"));
  EXPECT_EQ(Count("tenants_evicted"), 102);
  EXPECT_EQ(Count("robots_refused"), 0);
  // robot_0 kept its map through it all: its next task starts on it.
  service_->OnTask(Task("ep_2"));
  service_->OnRobot(Robot("ep_2", 1));
  service_->OnMemory(Memory("ep_2", 1), false);
  ASSERT_EQ(port_.actions.size(), 1u) << "robot_0 lost its tenant, and its map with it";
  EXPECT_EQ(port_.actions[0].episode_id(), "ep_2");
}

}  // namespace
}  // namespace mnemo::planner
