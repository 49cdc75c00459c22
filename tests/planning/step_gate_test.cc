#include "step_gate.h"

#include <gtest/gtest.h>

namespace mnemo::planner {
namespace {

using Clock = StepGate::Clock;

TEST(StepGateTest, PlansOnceMemoryAndRobotStateDescribeTheStepsResult) {
  StepGate g;
  const auto now = Clock::now();
  EXPECT_EQ(g.Check(nullptr, nullptr, nullptr, now), StepGate::Verdict::kIdle);
  g.Arm({"ep", 40, "t/3", 12}, now + std::chrono::seconds(5));
  const RobotProgress robot{"ep", 12, 40};
  MemoryProgress mem{"ep", 40, "t/2"};
  EXPECT_EQ(g.Check(&mem, &robot, nullptr, now), StepGate::Verdict::kWaiting);  // result not applied yet
  EXPECT_NE(g.Missing(&mem, &robot, nullptr).find("result t/3"), std::string::npos);
  mem.last_action_id = "t/3";
  // No ground truth expected: none needed.
  EXPECT_EQ(g.Check(&mem, &robot, nullptr, now), StepGate::Verdict::kReady);
  EXPECT_FALSE(g.armed());
}

TEST(StepGateTest, ADemonstratorAlsoWaitsForTheGroundTruthOfThatFrame) {
  StepGate g;
  const auto now = Clock::now();
  StepGate::Expect e{"ep", 40, "t/3", 12};
  e.truth = true;
  g.Arm(e, now + std::chrono::seconds(5));
  const MemoryProgress mem{"ep", 40, "t/3"};
  const RobotProgress robot{"ep", 12, 40};
  EXPECT_EQ(g.Check(&mem, &robot, nullptr, now), StepGate::Verdict::kWaiting);
  TruthProgress truth{"ep", 31};  // of the state before the step
  EXPECT_EQ(g.Check(&mem, &robot, &truth, now), StepGate::Verdict::kWaiting);
  EXPECT_NE(g.Missing(&mem, &robot, &truth).find("ground truth at frame 40 (has frame 31"), std::string::npos);
  truth = {"other", 50};  // another episode's
  EXPECT_EQ(g.Check(&mem, &robot, &truth, now), StepGate::Verdict::kWaiting);
  truth = {"ep", 40};
  EXPECT_EQ(g.Check(&mem, &robot, &truth, now), StepGate::Verdict::kReady);
}

TEST(StepGateTest, ASourceThatNeverCatchesUpIsWaitedForUntilTheDeadline) {
  StepGate g;
  const auto now = Clock::now();
  StepGate::Expect e{"ep", 40, "", 0};
  e.truth = true;
  g.Arm(e, now + std::chrono::seconds(1));
  const MemoryProgress mem{"ep", 40, ""};
  const RobotProgress robot{"ep", 0, 40};
  EXPECT_EQ(g.Check(&mem, &robot, nullptr, now), StepGate::Verdict::kWaiting);
  EXPECT_EQ(g.Missing(&mem, &robot, nullptr), "ground truth at frame 40 (none yet)");
  EXPECT_EQ(g.Check(&mem, &robot, nullptr, now + std::chrono::seconds(2)), StepGate::Verdict::kTimedOut);
  EXPECT_FALSE(g.armed());
}

}  // namespace
}  // namespace mnemo::planner
