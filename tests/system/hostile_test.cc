// A hostile or buggy peer on the domain of a running stack: it publishes the probe's inputs with
// the generated types. Each is rejected and counted, no service crashes or exits, nothing is
// written outside the memory's state_dir, and a normal episode still succeeds afterwards.
#include <sys/stat.h>

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/convert.h"
#include "dds/endpoint.h"
#include "dds/world_msg.h"
#include "dds_test_support.h"
#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "dds/health_publisher.h"
#include "test_support.h"
#include "world/home.h"
#include "world/tasks.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

int64_t CountersWithPrefix(const msg::Health& h, const std::string& prefix) {
  int64_t n = 0;
  for (const auto& c : h.counters()) {
    if (c.name().rfind(prefix, 0) == 0) n += c.value();
  }
  return n;
}

TEST(Hostile, EveryProbeInputIsRejectedCountedAndTheStackStillWorks) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string state_dir = test::TempDir("hostile_state");
  const std::string outside = std::filesystem::path(state_dir).parent_path().string() + "/x";
  auto memory = test::StartReady({"memory", "--domain", domain, "--set", "state_dir=" + state_dir, "--set",
                                  "service.health_period_s=0.2"});
  auto camera = test::StartReady({"camera_source", "--domain", domain, "--set", "sim.detector=gt", "--set",
                                  "service.health_period_s=0.2"});
  auto planner = test::StartReady({"planner", "--domain", domain, "--set", "service.health_period_s=0.2"});
  ASSERT_TRUE(memory && camera && planner);
  auto p = test::TestParticipant("mnemo/hostile");
  ASSERT_TRUE(p);
  std::string error;
  using namespace dds::topics;
  Inbox<msg::Health> health;
  Inbox<msg::TaskFeedback> outcomes;
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*p, kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto outcome_reader = dds::Reader<msg::TaskFeedbackPubSubType>::Create(*p, kTaskFeedback, [&](const auto& f) { outcomes.Push(f); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, kActions, &error);
  auto results = dds::Writer<msg::ActionResultPubSubType>::Create(*p, kActionResults, &error);
  auto frames = dds::Writer<msg::FramePubSubType>::Create(*p, kFrames, &error);
  auto maps = dds::Writer<msg::StaticMapPubSubType>::Create(*p, kStaticMap, &error);
  auto tasks = dds::Writer<msg::TaskPubSubType>::Create(*p, kTasks, &error);
  auto robots = dds::Writer<msg::RobotStatePubSubType>::Create(*p, kRobotState, &error);
  auto assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*p, kAssignments, &error);
  auto memory_states = dds::Writer<msg::MemoryStatePubSubType>::Create(*p, kMemoryState, &error);
  ASSERT_TRUE(health_reader && outcome_reader && actions && results && frames && maps && tasks && robots && assignments &&
              memory_states) << error;
  ASSERT_TRUE(actions->WaitForMatched(2, 20s) && results->WaitForMatched(2, 20s) && frames->WaitForMatched(1, 20s) &&
              maps->WaitForMatched(2, 20s) && tasks->WaitForMatched(2, 20s) && robots->WaitForMatched(2, 20s) &&
              assignments->WaitForMatched(1, 20s) && outcome_reader->WaitForMatched(1, 20s));

  // 1. An Action with an empty action_id, and a result with an empty action_id while no step is
  //    in flight (the planner used to match "" and crash on a null TaskPlanner).
  msg::Action a;
  a.robot_id("robot_0");
  msg::SkillCall wait_call;
  wait_call.skill(msg::SKILL_WAIT);
  a.calls().push_back(wait_call);
  ASSERT_TRUE(actions->Write(a));
  msg::ActionResult r;
  r.robot_id("robot_0");
  r.success(true);
  ASSERT_TRUE(results->Write(r));
  // 2. A frame whose principal point is NaN (the memory used to turn it into INT_MIN pixels).
  msg::Frame f;
  f.robot_id("robot_0");
  f.episode_id("episode_0");
  f.seq(999999);
  msg::CameraIntrinsics k;
  k.width(8);
  k.height(8);
  k.fx(10);
  k.fy(10);
  k.cx(std::nan(""));
  k.cy(4);
  k.depth_scale(0.001);
  f.intrinsics(k);
  f.world_T_camera(dds::ToMsg(Eigen::Isometry3d::Identity()));
  f.depth().assign(128, 0);
  ASSERT_TRUE(frames->Write(f));
  // 3. A static map whose robot id walks out of the state directory.
  msg::StaticMap m;
  m.robot_id("../../../x/pwned");
  m.episode_id("e1");
  ASSERT_TRUE(maps->Write(m));
  // 4. A 1e7 m furniture box (the planner used to spin in ReceptacleMap).
  msg::StaticMap huge;
  huge.robot_id("robot_9");
  huge.episode_id("e1");
  msg::Furniture box;
  box.id("table_1");
  box.type("DiningTable");
  box.size(dds::ToMsg(Eigen::Vector3d(1e7, 1, 1)));
  huge.furniture().push_back(box);
  huge.grid().resolution_m(0.05);
  ASSERT_TRUE(maps->Write(huge));
  // 5. A 1 MB instruction, and a task for a robot id that is not an id.
  msg::Task big;
  big.robot_id("robot_0");
  big.episode_id("e2");
  big.task_id("t_big");
  big.instruction(std::string(1 << 20, 'x'));
  msg::GoalPredicate g;
  g.predicate("on");
  g.subject("Mug");
  g.target("CounterTop");
  big.goals().push_back(g);
  ASSERT_TRUE(tasks->Write(big));
  msg::Task nobody = big;
  nobody.robot_id("robot 0; rm -rf /");
  nobody.instruction("x");
  ASSERT_TRUE(tasks->Write(nobody));
  // 6. A NaN robot pose.
  msg::RobotState s;
  s.robot_id("robot_0");
  s.world_T_base(dds::ToMsg(Eigen::Isometry3d::Identity()));
  s.world_T_camera(dds::ToMsg(Eigen::Isometry3d::Identity()));
  auto pose = s.world_T_base();
  pose.position().x(std::nan(""));
  s.world_T_base(pose);
  ASSERT_TRUE(robots->Write(s));
  // 7. Foreign samples for a robot whose owners are alive: a memory state with version 2^62 (the
  //    planner used to ignore every real update after it) and a static map with a new episode
  //    (it used to reset robot_0's memory and overwrite its file).
  // First writer wins: the forgery comes only after the real memory has spoken to both readers.
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "memory" && dds::CounterIn(h, "episodes") >= 1; }, 20s));
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "planner" && dds::CounterIn(h, "memory_states") >= 1; }, 20s));
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "camera_source" && dds::CounterIn(h, "memory_acks") >= 1; }, 20s));
  ASSERT_TRUE(memory_states->WaitForMatched(2, 20s));
  msg::MemoryState forged;
  forged.robot_id("robot_0");
  forged.episode_id("episode_0");
  forged.version(1ull << 62);
  forged.frame_seq(1ull << 62);
  ASSERT_TRUE(memory_states->Write(forged));
  msg::StaticMap hijack;
  hijack.robot_id("robot_0");
  hijack.episode_id("hijacked");
  hijack.grid().resolution_m(0.05);
  ASSERT_TRUE(maps->Write(hijack));

  // Each refusal is counted where it was refused.
  auto counted = [&](const std::string& service, const std::string& prefix, int64_t at_least) {
    return health.WaitFor(
        [&](const msg::Health& h) { return h.service() == service && CountersWithPrefix(h, prefix) >= at_least; }, 20s);
  };
  EXPECT_TRUE(counted("camera_source", "rejected/mnemo/planner/actions/", 1)) << "empty action_id";
  EXPECT_TRUE(counted("planner", "rejected/mnemo/robot/action_results/action_id", 1)) << "empty result id";
  {
    // The frame writer matched the memory's reader, but with data-sharing the reader may match
    // the writer later and miss a volatile sample written before (seen once under -j2 load): the
    // frame goes again until the memory has judged one, each copy refused alike.
    bool refused = counted("memory", "rejected/mnemo/camera/frames/principal", 1).has_value();
    for (int again = 0; again < 5 && !refused; ++again) {
      ASSERT_TRUE(frames->Write(f));
      refused = counted("memory", "rejected/mnemo/camera/frames/principal", 1).has_value();
    }
    EXPECT_TRUE(refused) << "NaN cx";
  }
  EXPECT_TRUE(counted("memory", "rejected/mnemo/world/static_map/robot_id", 1)) << "path traversal";
  EXPECT_TRUE(counted("memory", "rejected/mnemo/world/static_map/furniture", 1)) << "1e7 m box (memory)";
  EXPECT_TRUE(counted("planner", "rejected/mnemo/world/static_map/furniture", 1)) << "1e7 m box (planner)";
  EXPECT_TRUE(counted("planner", "rejected/mnemo/planner/tasks/instruction", 1)) << "1 MB instruction";
  EXPECT_TRUE(counted("planner", "rejected/mnemo/planner/tasks/robot_id", 1)) << "bad robot id";
  EXPECT_TRUE(counted("memory", "rejected/mnemo/robot/state/world_T_base", 1)) << "NaN pose";
  EXPECT_TRUE(counted("planner", "foreign/mnemo/memory/state", 1)) << "forged memory state (planner)";
  EXPECT_TRUE(counted("camera_source", "foreign/mnemo/memory/state", 1)) << "forged memory state (camera)";
  EXPECT_TRUE(counted("memory", "foreign/mnemo/world/static_map", 1)) << "foreign map (memory)";
  EXPECT_TRUE(counted("planner", "foreign/mnemo/world/static_map", 1)) << "foreign map (planner)";
  const auto mem_health = health.WaitFor([](const msg::Health& h) { return h.service() == "memory"; }, 5s);
  ASSERT_TRUE(mem_health);
  EXPECT_EQ(dds::CounterIn(*mem_health, "episodes"), 1) << "the foreign map reset the memory";
  EXPECT_FALSE(std::filesystem::exists(outside)) << "something was written outside state_dir";
  for (auto* proc : {memory.get(), camera.get(), planner.get()}) {
    EXPECT_FALSE(proc->Wait(0ms).has_value()) << "a service exited";
  }

  // A normal episode afterwards: the judge says success.
  const uint64_t seed = 0;
  const world::Home home = world::GenerateHome(seed);
  world::Rng rng(seed * 31 + 7);
  world::Task wt;
  ASSERT_TRUE(world::GenerateTask(home, world::TaskKind::kRearrange, rng, &wt));
  const msg::Task t = dds::TaskToMsg(wt, "robot_0", "after_probe");
  msg::EpisodeAssignment asg;
  asg.robot_id("robot_0");
  asg.assignment_id("after_probe");
  asg.episode_id("after_probe");
  asg.home_seed(seed);
  asg.task(t);
  ASSERT_TRUE(assignments->Write(asg));
  ASSERT_TRUE(tasks->Write(t));
  // 8. Another process commands the robot mid-episode (a second stack, a `mnemo play`): its
  //    assignment, task and action are refused and counted, and the episode goes on.
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) {
    return h.service() == "camera_source" && dds::CounterIn(h, "steps_succeeded") + dds::CounterIn(h, "steps_failed") >= 1;
  }, 60s)) << "the episode never took a step";
  auto stranger = test::TestParticipant("mnemo/stranger");
  ASSERT_TRUE(stranger);
  auto stranger_assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*stranger, kAssignments, &error);
  auto stranger_tasks = dds::Writer<msg::TaskPubSubType>::Create(*stranger, kTasks, &error);
  auto stranger_actions = dds::Writer<msg::ActionPubSubType>::Create(*stranger, kActions, &error);
  ASSERT_TRUE(stranger_assignments && stranger_tasks && stranger_actions) << error;
  ASSERT_TRUE(stranger_assignments->WaitForMatched(1, 20s) && stranger_tasks->WaitForMatched(2, 20s) &&
              stranger_actions->WaitForMatched(1, 20s));
  msg::Task hijack_task = t;
  hijack_task.episode_id("hijacked");
  msg::EpisodeAssignment stolen = asg;  // well-formed: only its sender is wrong
  stolen.assignment_id("hijacked");
  stolen.episode_id("hijacked");
  stolen.task(hijack_task);
  ASSERT_TRUE(stranger_assignments->Write(stolen));
  ASSERT_TRUE(stranger_tasks->Write(hijack_task));
  msg::Action move = a;
  move.episode_id("after_probe");
  move.action_id("stranger_1");
  ASSERT_TRUE(stranger_actions->Write(move));
  EXPECT_TRUE(counted("camera_source", "foreign/mnemo/trainer/assignments", 1)) << "another process's assignment";
  EXPECT_TRUE(counted("camera_source", "foreign/mnemo/planner/tasks", 1)) << "another process's task (camera)";
  EXPECT_TRUE(counted("planner", "foreign/mnemo/planner/tasks", 1)) << "another process's task (planner)";
  EXPECT_TRUE(counted("camera_source", "foreign/mnemo/planner/actions", 1)) << "another process's action";
  const auto done = outcomes.WaitFor([](const msg::TaskFeedback& fb) { return fb.episode_id() == "after_probe"; }, 120s);
  ASSERT_TRUE(done) << "no verdict for the normal episode";
  EXPECT_TRUE(done->success()) << done->percent_complete();
  EXPECT_EQ(planner->Stop(), 0);
  EXPECT_EQ(camera->Stop(), 0);
  EXPECT_EQ(memory->Stop(), 0);
}


// A memory that is matched but never answers (a peer with a memory-state writer and a frame
// reader): after two silent waits in a row the camera re-creates its frames writer, the path
// that heals Fast DDS 2.9.1's data-sharing writer after a reader's SIGKILL (README, "Restarts
// after SIGKILL"). The reset is counted, and frames written afterwards still reach the reader.
TEST(Faults, ACameraWhoseMemoryStaysSilentReCreatesItsFramesWriterAndFramesStillArrive) {
  const std::string domain = std::to_string(test::TestDomain());
  auto camera = test::StartReady({"camera_source", "--domain", domain, "--set", "sim.detector=gt", "--set",
                                  "sim.memory_ack_timeout_s=0.3", "--set", "service.health_period_s=0.2"});
  ASSERT_TRUE(camera);
  auto p = test::TestParticipant("mnemo/silent_memory");
  ASSERT_TRUE(p);
  std::string error;
  using namespace dds::topics;
  Inbox<msg::Health> health;
  Inbox<uint64_t> frame_seqs;
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*p, kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto frame_reader = dds::Reader<msg::FramePubSubType>::Create(*p, kFrames, [&](const msg::Frame& f) { frame_seqs.Push(f.seq()); }, &error);
  auto memory_states = dds::Writer<msg::MemoryStatePubSubType>::Create(*p, kMemoryState, &error);  // never written
  auto assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*p, kAssignments, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, kActions, &error);
  ASSERT_TRUE(health_reader && frame_reader && memory_states && assignments && actions) << error;
  ASSERT_TRUE(memory_states->WaitForMatched(1, 20s) && frame_reader->WaitForMatched(1, 20s) &&
              assignments->WaitForMatched(1, 20s) && actions->WaitForMatched(1, 20s));

  const uint64_t seed = 0;
  const world::Home home = world::GenerateHome(seed);
  world::Rng rng(seed * 31 + 7);
  world::Task wt;
  ASSERT_TRUE(world::GenerateTask(home, world::TaskKind::kRearrange, rng, &wt));
  msg::EpisodeAssignment asg;
  asg.robot_id("robot_0");
  asg.assignment_id("silent");
  asg.episode_id("silent");
  asg.home_seed(seed);
  asg.task(dds::TaskToMsg(wt, "robot_0", "silent"));
  ASSERT_TRUE(assignments->Write(asg));
  auto navigate = [&](int step, const world::Furniture& to) {
    msg::Action a;
    a.robot_id("robot_0");
    a.episode_id("silent");
    a.action_id("silent/" + std::to_string(step));
    msg::SkillCall c;
    c.skill(msg::SKILL_NAVIGATE);
    c.args().push_back(to.id);
    c.has_target_position(true);
    c.target_position(dds::ToMsg(Eigen::Vector3d(to.box.center())));
    a.calls().push_back(c);
    return actions->Write(a);
  };
  ASSERT_GE(home.furniture.size(), 2u);
  ASSERT_TRUE(navigate(0, home.furniture[0]));
  auto reset = health.WaitFor(
      [](const msg::Health& h) { return h.service() == "camera_source" && dds::CounterIn(h, "frame_writer_resets") >= 1; }, 60s);
  ASSERT_TRUE(reset) << "the camera never re-created its frames writer";
  EXPECT_EQ(dds::CounterIn(*reset, "frame_writer_failures"), 0);
  const auto newest = frame_seqs.WaitFor([](uint64_t) { return true; }, 20s);
  ASSERT_TRUE(newest) << "no frame at all";
  const uint64_t seen = *newest;
  ASSERT_TRUE(navigate(1, home.furniture[1]));
  EXPECT_TRUE(frame_seqs.WaitFor([&](uint64_t s) { return s > seen; }, 60s)) << "no frame after the writer was re-created";
  EXPECT_EQ(camera->Stop(), 0);
}

}  // namespace
}  // namespace mnemo
