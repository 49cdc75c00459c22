// The planner process takes a learned likelihood model as a versioned policy update, refuses a
// malformed one with a counted rejection, and does not start a task on an older policy than the
// one it was handed out for (within policy_wait_s).
#include <gtest/gtest.h>

#include "core/inbox.h"
#include "dds/endpoint.h"
#include "dds/world_msg.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/records/likelihood.pb.h"
#include "planning/likelihood.h"
#include "dds_test_support.h"
#include "dds/health_publisher.h"
#include "test_support.h"
#include "world/home.h"
#include "world/tasks.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

msg::PolicyUpdate SomePolicy(uint32_t version) {
  planning::LearnedLikelihood model;
  model.Observe("kitchen", "Fridge", "Apple", true);
  records::LikelihoodModel proto;
  model.ToProto(&proto);
  std::string bytes;
  proto.SerializeToString(&bytes);
  msg::PolicyUpdate u;
  u.model("likelihood");
  u.version(version);
  u.format("mnemo.records.LikelihoodModel");
  u.payload(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  return u;
}

TEST(PlannerSystem, AcceptsAVersionedPolicyUpdateAndRejectsAMalformedOne) {
  auto planner = test::StartReady({"planner", "--domain", std::to_string(test::TestDomain()), "--set", "likelihood=learned",
                                   "--set", "service.health_period_s=0.2"});
  ASSERT_TRUE(planner);
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::Health> health;
  auto reader = dds::Reader<msg::HealthPubSubType>::Create(*p, dds::topics::kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto writer = dds::Writer<msg::PolicyUpdatePubSubType>::Create(*p, dds::topics::kPolicy, &error);
  ASSERT_TRUE(reader && writer) << error;
  ASSERT_TRUE(writer->WaitForMatched(1, 20s));

  planning::LearnedLikelihood model;
  model.Observe("kitchen", "Fridge", "Apple", true);
  records::LikelihoodModel proto;
  model.ToProto(&proto);
  std::string bytes;
  ASSERT_TRUE(proto.SerializeToString(&bytes));
  msg::PolicyUpdate u;
  u.model("likelihood");
  u.version(7);
  u.format("mnemo.records.LikelihoodModel");
  u.payload(std::vector<uint8_t>(bytes.begin(), bytes.end()));
  ASSERT_TRUE(writer->Write(u));
  EXPECT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "planner" && dds::CounterIn(h, "policy_version", -1) == 7; }));

  u.version(8);
  u.payload(std::vector<uint8_t>{0xff, 0x01, 0x02});
  ASSERT_TRUE(writer->Write(u));
  EXPECT_TRUE(health.WaitFor([](const msg::Health& h) { return dds::CounterIn(h, "inputs_rejected", -1) >= 1; }));
  const auto last = health.WaitFor([](const msg::Health& h) { return dds::CounterIn(h, "inputs_rejected", -1) >= 1; });
  ASSERT_TRUE(last);
  EXPECT_EQ(dds::CounterIn(*last, "policy_version", -1), 7);  // the bad one did not replace the good one

  // A well-formed older version from the same trainer is a replay: refused; a newer one is taken.
  const int64_t rejected = dds::CounterIn(*last, "inputs_rejected");
  ASSERT_TRUE(writer->Write(SomePolicy(6)));
  const auto replay = health.WaitFor([&](const msg::Health& h) { return dds::CounterIn(h, "inputs_rejected", -1) > rejected; });
  ASSERT_TRUE(replay) << "an older version was not refused";
  EXPECT_EQ(dds::CounterIn(*replay, "policy_version", -1), 7);
  ASSERT_TRUE(writer->Write(SomePolicy(9)));
  EXPECT_TRUE(health.WaitFor([](const msg::Health& h) { return dds::CounterIn(h, "policy_version", -1) == 9; }));

  // Another process (a second stack's trainer, a forger) while this one is on the domain: its
  // version 999999 is refused and counted, and the planner keeps following the first.
  auto stranger = test::TestParticipant("mnemo/stranger");
  ASSERT_TRUE(stranger);
  auto forged = dds::Writer<msg::PolicyUpdatePubSubType>::Create(*stranger, dds::topics::kPolicy, &error);
  ASSERT_TRUE(forged && forged->WaitForMatched(1, 20s));
  ASSERT_TRUE(forged->Write(SomePolicy(999999)));
  const auto refused = health.WaitFor(
      [](const msg::Health& h) { return dds::CounterIn(h, "foreign/mnemo/trainer/policy") >= 1; });
  ASSERT_TRUE(refused) << "a policy from another process was not refused";
  EXPECT_EQ(dds::CounterIn(*refused, "policy_version", -1), 9);
  ASSERT_TRUE(writer->Write(SomePolicy(10)));
  EXPECT_TRUE(health.WaitFor([](const msg::Health& h) { return dds::CounterIn(h, "policy_version", -1) == 10; }));
  EXPECT_EQ(planner->Stop(), 0);
}


// Tasks and policies come on separate topics in no fixed order. A task handed out for policy N
// waits for N; if N never comes it starts after policy_wait_s on what there is, counted.
TEST(PlannerSystem, ATaskWaitsForThePolicyItWasHandedOutForAndStartsCountedWhenItNeverComes) {
  const std::string domain = std::to_string(test::TestDomain());
  constexpr double kWaitS = 3.0;
  auto camera = test::StartReady({"camera_source", "--domain", domain, "--set", "sim.detector=gt"});
  auto planner = test::StartReady({"planner", "--domain", domain, "--set", "likelihood=learned", "--set",
                                   "policy_wait_s=" + std::to_string(kWaitS), "--set", "memory_wait_s=0.5", "--set",
                                   "service.health_period_s=0.2"});
  ASSERT_TRUE(camera && planner);
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  using namespace dds::topics;
  Inbox<msg::Health> health;
  Inbox<std::string> actions;  // episode ids of the actions seen
  auto health_reader = dds::Reader<msg::HealthPubSubType>::Create(*p, kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto action_reader =
      dds::Reader<msg::ActionPubSubType>::Create(*p, kActions, [&](const msg::Action& a) { actions.Push(a.episode_id()); }, &error);
  auto assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*p, kAssignments, &error);
  auto tasks = dds::Writer<msg::TaskPubSubType>::Create(*p, kTasks, &error);
  auto policies = dds::Writer<msg::PolicyUpdatePubSubType>::Create(*p, kPolicy, &error);
  ASSERT_TRUE(health_reader && action_reader && assignments && tasks && policies) << error;
  ASSERT_TRUE(action_reader->WaitForMatched(1, 20s) && assignments->WaitForMatched(1, 20s) && tasks->WaitForMatched(1, 20s) &&
              policies->WaitForMatched(1, 20s));

  auto hand_out = [&](const std::string& robot, const std::string& episode, uint32_t min_policy) {
    const uint64_t seed = 0;
    const world::Home home = world::GenerateHome(seed);
    world::Rng rng(seed * 31 + 7);
    world::Task wt;
    if (!world::GenerateTask(home, world::TaskKind::kRearrange, rng, &wt)) return false;
    msg::Task t = dds::TaskToMsg(wt, robot, episode);
    t.min_policy_version(min_policy);
    msg::EpisodeAssignment a;
    a.robot_id(robot);
    a.assignment_id(episode);
    a.episode_id(episode);
    a.home_seed(seed);
    a.task(t);
    return assignments->Write(a) && tasks->Write(t);
  };

  // Version 5 never comes: the task starts after the wait, and says so.
  const auto handed_out = std::chrono::steady_clock::now();
  ASSERT_TRUE(hand_out("robot_0", "stale", 5));
  ASSERT_TRUE(actions.WaitFor([](const std::string& ep) { return ep == "stale"; }, 60s)) << "the task never started";
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - handed_out).count(), kWaitS)
      << "it started before its wait was over";
  EXPECT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "planner" && dds::CounterIn(h, "stale_policy_starts") == 1; }));

  // Version 6 is out before the task: it starts on it, and nothing more is counted stale.
  ASSERT_TRUE(policies->Write(SomePolicy(6)));
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "planner" && dds::CounterIn(h, "policy_version") == 6; }));
  ASSERT_TRUE(hand_out("robot_0", "fresh", 6));
  ASSERT_TRUE(actions.WaitFor([](const std::string& ep) { return ep == "fresh"; }, 60s)) << "the task never started";
  const auto last = health.WaitFor([](const msg::Health& h) { return h.service() == "planner"; });
  ASSERT_TRUE(last);
  EXPECT_EQ(dds::CounterIn(*last, "stale_policy_starts"), 1);
  EXPECT_EQ(planner->Stop(), 0);
  EXPECT_EQ(camera->Stop(), 0);
}

}  // namespace
}  // namespace mnemo
