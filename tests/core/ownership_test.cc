#include "core/ownership.h"

#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "core/ids.h"
#include "core/rate_limited_log.h"

namespace mnemo {
namespace {

TEST(Ownership, TheFirstWriterOwnsAKeyUntilItIsGone) {
  Ownership o;
  std::set<std::string> alive = {"camera_a", "intruder"};
  auto is_alive = [&](const std::string& w) { return alive.count(w) > 0; };
  EXPECT_EQ(o.Check("robot_0", "camera_a", is_alive), Ownership::Verdict::kNewOwner);
  EXPECT_EQ(o.Check("robot_0", "camera_a", is_alive), Ownership::Verdict::kOwner);
  EXPECT_EQ(o.Check("robot_0", "intruder", is_alive), Ownership::Verdict::kForeign);
  EXPECT_EQ(o.Check("robot_1", "intruder", is_alive), Ownership::Verdict::kNewOwner) << "keys are owned apart";
  alive.erase("camera_a");  // the owner's process died
  EXPECT_EQ(o.Check("robot_0", "camera_b", is_alive), Ownership::Verdict::kNewOwner);
  alive.insert("camera_b");
  EXPECT_EQ(o.Check("robot_0", "camera_b", is_alive), Ownership::Verdict::kOwner);
  EXPECT_EQ(o.Check("robot_0", "intruder", is_alive), Ownership::Verdict::kForeign);
  o.Forget("robot_0");
  EXPECT_EQ(o.Check("robot_0", "intruder", is_alive), Ownership::Verdict::kNewOwner);
}

// Owns asks without claiming: what a reader uses for a sample that may not make its writer the
// owner (a trainer's records of an episode it did not hand out).
TEST(Ownership, OwnsAsksWithoutClaiming) {
  Ownership o;
  auto is_alive = [](const std::string&) { return true; };
  EXPECT_FALSE(o.Owns("records", "collector"));
  EXPECT_EQ(o.size(), 0u) << "asking claimed the key";
  EXPECT_EQ(o.Check("records", "collector", is_alive), Ownership::Verdict::kNewOwner);
  EXPECT_TRUE(o.Owns("records", "collector"));
  EXPECT_FALSE(o.Owns("records", "stranger"));
  EXPECT_FALSE(o.Owns("robot_0", "collector")) << "keys are owned apart";
}

// A restart of the owner's service (what Participant::Supersedes says) takes over while the dead
// process's writer is still matched; anyone else still waits for the owner to be gone.
TEST(Ownership, ARestartOfTheOwnerTakesOverAtOnceAndNoOneElseDoes) {
  Ownership o;
  std::set<std::string> alive = {"camera_a", "camera_a2", "intruder"};
  auto is_alive = [&](const std::string& w) { return alive.count(w) > 0; };
  auto restart_of = [](const std::string& successor, const std::string& owner) {
    return successor == owner + "2";  // camera_a2 restarts camera_a
  };
  EXPECT_EQ(o.Check("robot_0", "camera_a", is_alive, restart_of), Ownership::Verdict::kNewOwner);
  EXPECT_EQ(o.Check("robot_0", "intruder", is_alive, restart_of), Ownership::Verdict::kForeign);
  EXPECT_EQ(o.Check("robot_0", "camera_a2", is_alive, restart_of), Ownership::Verdict::kHandover);
  EXPECT_EQ(o.Check("robot_0", "camera_a", is_alive, restart_of), Ownership::Verdict::kForeign)
      << "the old process, still matched, is refused from now on";
  EXPECT_EQ(o.Check("robot_0", "camera_a2", is_alive, restart_of), Ownership::Verdict::kOwner);
}

// 2000 ghost maps once made 64 memory tenants: a flood of made-up keys costs a bounded table, and
// the live owners keep their keys through it.
TEST(Ownership, AFloodOfKeysIsBoundedAndNeverEvictsALiveOwner) {
  Ownership o;
  std::set<std::string> alive = {"camera_a", "flooder"};
  auto is_alive = [&](const std::string& w) { return alive.count(w) > 0; };
  ASSERT_EQ(o.Check("robot_0", "camera_a", is_alive), Ownership::Verdict::kNewOwner);
  int refused = 0;
  for (size_t k = 0; k < Ownership::kMaxKeys + 100; ++k) {
    if (o.Check("ghost_" + std::to_string(k), "flooder", is_alive) == Ownership::Verdict::kForeign) ++refused;
  }
  EXPECT_EQ(o.size(), Ownership::kMaxKeys);
  EXPECT_EQ(refused, 101) << "while every owner is alive, a new key is refused";
  EXPECT_EQ(o.Check("robot_0", "camera_a", is_alive), Ownership::Verdict::kOwner) << "the live owner kept its key";
  EXPECT_EQ(o.Check("robot_0", "flooder", is_alive), Ownership::Verdict::kForeign);
  alive.erase("flooder");  // the flooder left: its keys make room
  EXPECT_EQ(o.Check("robot_1", "camera_b", is_alive), Ownership::Verdict::kNewOwner);
  EXPECT_EQ(o.size(), Ownership::kMaxKeys);
}

TEST(Ids, OnlySafeBoundedIdsPass) {
  std::string why;
  EXPECT_TRUE(ValidRobotId("robot_0", &why));
  EXPECT_TRUE(ValidId("home3_task/4", &why));
  for (const std::string& bad : std::vector<std::string>{"", "../../../x/pwned", "robot 0", "a/b", std::string(64, 'a'), ".hidden", "r\n0"}) {
    EXPECT_FALSE(ValidRobotId(bad, &why)) << bad;
  }
  EXPECT_FALSE(ValidId("../etc/passwd", &why));
  EXPECT_FALSE(ValidId("/abs", &why));
  EXPECT_NE(why.find("'"), std::string::npos);
}

TEST(RateLimitedLog, CutsLongFieldsAndCountsWhatItHoldsBack) {
  const std::string cut = RateLimitedLog::Cut(std::string(1 << 20, 'x'), 100);
  EXPECT_LT(cut.size(), 140u);
  EXPECT_NE(cut.find("more bytes"), std::string::npos);
  EXPECT_EQ(RateLimitedLog::Cut("short", 100), "short");
  RateLimitedLog log(std::chrono::hours(1));
  auto logger = spdlog::default_logger();
  log.Warn(*logger, "first");
  log.Warn(*logger, "second");
  log.Warn(*logger, "third");
  EXPECT_EQ(log.suppressed(), 2u);
}

}  // namespace
}  // namespace mnemo
