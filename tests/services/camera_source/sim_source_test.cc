#include "sim_source.h"

#include <gtest/gtest.h>

namespace mnemo::camera_source {
namespace {

TEST(SimSource, StepsEmitFramesAndAreJudgedAgainstTheirTarget) {
  SimOptions o;
  o.home_seed = 3;
  std::vector<uint64_t> seqs;
  size_t last_detections = 0;
  SimSource sim(o, [&](const SimFrame& f) {
    seqs.push_back(f.seq);
    last_detections = f.detections.size();
    EXPECT_EQ(f.image.depth_mm.size(), 320u * 240u);
    EXPECT_EQ(f.mask.size(), 320u * 240u);
  });
  sim.EmitCurrentView();
  ASSERT_EQ(seqs.size(), 1u);
  const std::string target = sim.home().furniture[0].id;
  const auto r = sim.ExecuteStep({{world::Skill::kNavigate, {target}}}, {{"at", "", target, false}});
  EXPECT_TRUE(r.success) << r.failure_reason;
  EXPECT_TRUE(r.target_reached) << r.target_reason;
  EXPECT_GT(seqs.size(), 1u);
  for (size_t k = 1; k < seqs.size(); ++k) EXPECT_EQ(seqs[k], seqs[k - 1] + 1);
  // A step whose target is not reached: it ran, but the world is not as it should be.
  const auto miss = sim.ExecuteStep({{world::Skill::kWait, {}}}, {{"holding", sim.home().objects[0].id, "", false}});
  EXPECT_TRUE(miss.success);
  EXPECT_FALSE(miss.target_reached);
  EXPECT_FALSE(miss.target_reason.empty());
  const auto bad = sim.ExecuteStep({{world::Skill::kPick, {"nothing_1"}}, {world::Skill::kWait, {}}}, {});
  EXPECT_FALSE(bad.success);
  EXPECT_EQ(bad.calls_executed, 0u);
  EXPECT_NE(bad.failure_reason.find("nothing_1"), std::string::npos);
  EXPECT_FALSE(sim.ExecuteStep({}, {}).success);
}

// A pick that finds nothing of its category where the memory put it fails with a typed cause,
// and its reason says only what the robot perceived: its own name for the object and what its
// close look at the spot saw, never the world's ids or true distances.
TEST(SimSource, AFailedPickSaysWhatTheCloseLookSawAndNamesNoTrueObject) {
  SimOptions o;
  o.home_seed = 3;
  SimSource sim(o, [](const SimFrame&) {});
  sim.EmitCurrentView();
  const auto& obj = sim.home().objects[0];
  // Go to the object, then ask for another category right where it is.
  ASSERT_TRUE(sim.ExecuteStep({{world::Skill::kNavigate, {obj.id}}}, {}).success);
  const std::string other = obj.type == "Apple" ? "pillow_90" : "apple_90";
  world::SkillCall pick{world::Skill::kPick, {other}, sim.home().initial[0].position};
  const auto r = sim.ExecuteStep({pick}, {});
  ASSERT_FALSE(r.success);
  EXPECT_EQ(r.cause, FailureCause::kNotFound);
  EXPECT_NE(r.failure_reason.find("no " + other + " within 50 cm of where it was expected; a close look there saw "),
            std::string::npos) << r.failure_reason;
  for (const auto& any : sim.home().objects) {
    EXPECT_EQ(r.failure_reason.find(any.id + " "), std::string::npos) << "names the world's " << any.id << ": " << r.failure_reason;
    EXPECT_EQ(r.failure_reason.find(any.id + ","), std::string::npos) << r.failure_reason;
  }
  EXPECT_EQ(r.failure_reason.find(" cm,"), std::string::npos) << r.failure_reason;
  if (!r.seen_instead.empty()) {
    EXPECT_NE(r.failure_reason.find("saw a " + r.seen_instead), std::string::npos) << r.failure_reason;
  }
}

TEST(SimSource, DoneEndsTheEpisodeAndTheTaskIsJudged) {
  SimOptions o;
  o.home_seed = 5;
  SimSource sim(o, [](const SimFrame&) {});
  world::Task t;
  t.id = "t1";
  t.goals = {{"found", sim.home().objects[0].type, "", false}};
  sim.SetTask(t);
  const auto r = sim.ExecuteStep({{world::Skill::kNavigate, {sim.home().objects[0].id}}, {world::Skill::kDone, {}}}, {});
  ASSERT_TRUE(r.success) << r.failure_reason;
  EXPECT_TRUE(r.episode_done);
  const auto judged = sim.JudgeTask();
  EXPECT_TRUE(judged.known);
  EXPECT_EQ(judged.planning_cycles, 1u);
  EXPECT_EQ(judged.sim_steps, 2u);
  // The first object may sit in a closed fridge: then it is not "found" by standing there.
  const bool exposed = sim.world().ObjectExposed(0);
  EXPECT_EQ(judged.evaluation.success, exposed);
}

TEST(SimSource, ObservedObjectsAccumulateAndResetClearsThem) {
  SimOptions o;
  o.home_seed = 2;
  SimSource sim(o, [](const SimFrame&) {});
  for (const auto& room : sim.home().rooms) sim.ExecuteStep({{world::Skill::kExplore, {room.id}}}, {});
  EXPECT_GT(sim.observed_objects().size(), sim.home().objects.size() / 3);
  std::string error;
  ASSERT_TRUE(sim.Reset(9, "episode_9", nullptr, &error));
  EXPECT_TRUE(sim.observed_objects().empty());
  EXPECT_EQ(sim.home().seed, 9u);
  world::WorldState bad;
  EXPECT_FALSE(sim.Reset(9, "episode_10", &bad, &error));
  EXPECT_NE(error.find("snapshot"), std::string::npos);
}

}  // namespace
}  // namespace mnemo::camera_source
