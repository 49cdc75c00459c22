// camera_source and memory as real processes: the published memory state matches the world's
// ground truth after a tour, survives a restart of the memory process, and resets on a new
// episode.
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>

#include <gtest/gtest.h>

#include "dds/convert.h"
#include "dds/endpoint.h"
#include "dds/health_publisher.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "memory_msg.h"
#include "core/inbox.h"
#include "dds_test_support.h"
#include "test_support.h"

namespace mnemo {
namespace {

using namespace std::chrono_literals;

template <class T>
using Inbox = mnemo::Inbox<T>;

TEST(MemorySystem, TracksTheWorldSurvivesARestartAndResetsPerEpisode) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string state_dir = test::TempDir("memory-state");
  auto camera = test::StartReady({"camera_source", "--domain", domain, "--set", "sim.home_seed=1", "--set",
                                  "sim.detector=gt"});
  auto memory = test::StartReady({"memory", "--domain", domain, "--set", "state_dir=" + state_dir});
  ASSERT_TRUE(camera && memory);

  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::StaticMap> maps;
  Inbox<msg::MemoryState> states;
  Inbox<msg::ActionResult> results;
  Inbox<msg::GroundTruth> truth;
  auto r1 = dds::Reader<msg::StaticMapPubSubType>::Create(*p, dds::topics::kStaticMap, [&](const auto& m) { maps.Push(m); }, &error);
  auto r2 = dds::Reader<msg::MemoryStatePubSubType>::Create(*p, dds::topics::kMemoryState, [&](const auto& s) { states.Push(s); }, &error);
  auto r3 = dds::Reader<msg::ActionResultPubSubType>::Create(*p, dds::topics::kActionResults, [&](const auto& r) { results.Push(r); }, &error);
  auto r4 = dds::Reader<msg::GroundTruthPubSubType>::Create(*p, dds::topics::kGroundTruth, [&](const auto& g) { truth.Push(g); }, &error);
  auto actions = dds::Writer<msg::ActionPubSubType>::Create(*p, dds::topics::kActions, &error);
  auto assignments = dds::Writer<msg::EpisodeAssignmentPubSubType>::Create(*p, dds::topics::kAssignments, &error);
  ASSERT_TRUE(r1 && r2 && r3 && r4 && actions && assignments) << error;
  const auto map = maps.WaitFor([](const auto&) { return true; });
  ASSERT_TRUE(map);
  ASSERT_TRUE(actions->WaitForMatched(2, 20s));  // camera_source and memory

  int k = 0;
  for (const auto& room : map->rooms()) {
    msg::Action a;
    a.robot_id("robot_0");
    a.action_id("explore_" + std::to_string(k++));
    msg::SkillCall c;
    c.skill(msg::SKILL_EXPLORE);
    c.args({room.id()});
    a.calls().push_back(c);
    ASSERT_TRUE(actions->Write(a));
    ASSERT_TRUE(results.WaitFor([&](const msg::ActionResult& r) { return r.action_id() == a.action_id(); }));
  }
  const auto gt = truth.WaitFor([](const msg::GroundTruth& g) { return g.observed_ids().size() > 5; });
  ASSERT_TRUE(gt);
  const auto ms = states.WaitFor([&](const msg::MemoryState& s) { return s.frame_seq() >= gt->frame_seq() && s.version() > 0; });
  ASSERT_TRUE(ms);
  const auto score = memory::ScoreMemoryState(*ms, *gt);
  std::printf("memory node F1 %.3f edge F1 %.3f\n", score.node_f1(), score.edge_f1());
  EXPECT_GE(score.node_f1(), 0.85) << "tp " << score.tp_nodes << " of gt " << score.gt_nodes << ", pred " << score.pred_nodes;
  EXPECT_GE(score.edge_f1(), 0.8);

  // Restart the memory process: it resumes from disk and republishes the same memory.
  EXPECT_EQ(memory->Stop(), 0);
  states.Clear();  // only what the new process publishes counts
  memory = test::StartReady({"memory", "--domain", domain, "--set", "state_dir=" + state_dir});
  ASSERT_TRUE(memory);
  const auto resumed = states.WaitFor([&](const msg::MemoryState& s) {
    return s.episode_id() == ms->episode_id() && s.version() >= ms->version() && s.entities().size() == ms->entities().size();
  });
  ASSERT_TRUE(resumed) << "no resumed state with version " << ms->version();

  // A new episode in another home: back to M^0 (furniture only).
  msg::EpisodeAssignment as;
  as.robot_id("robot_0");
  as.assignment_id("e2");
  as.episode_id("episode_2");
  as.home_seed(6);
  ASSERT_TRUE(assignments->WaitForMatched(1, 20s));
  ASSERT_TRUE(assignments->Write(as));
  const auto fresh = states.WaitFor([](const msg::MemoryState& s) { return s.episode_id() == "episode_2"; });
  ASSERT_TRUE(fresh);
  const auto map2 = maps.WaitFor([](const msg::StaticMap& m) { return m.episode_id() == "episode_2"; });
  ASSERT_TRUE(map2);
  size_t statics = 0;
  for (const auto& e : fresh->entities()) statics += e.is_static();
  EXPECT_EQ(statics, map2->furniture().size());
}

// Maps for robots that never send a frame (a flood of ghost maps, an idle start-up) make tenants,
// but no state file: a restart resumes only memories that saw something, so none can hold a
// robot's slot against it.
TEST(MemorySystem, ATenantThatNeverReceivedAFrameIsNotPersisted) {
  const std::string domain = std::to_string(test::TestDomain());
  const std::string state_dir = test::TempDir("memory-ghosts");
  auto memory = test::StartReady({"memory", "--domain", domain, "--set", "state_dir=" + state_dir, "--set",
                                  "service.health_period_s=0.2"});
  ASSERT_TRUE(memory);
  auto p = test::TestParticipant();
  ASSERT_TRUE(p);
  std::string error;
  Inbox<msg::Health> health;
  auto hr = dds::Reader<msg::HealthPubSubType>::Create(*p, dds::topics::kHealth, [&](const auto& h) { health.Push(h); }, &error);
  auto maps = dds::Writer<msg::StaticMapPubSubType>::Create(*p, dds::topics::kStaticMap, &error);
  ASSERT_TRUE(hr && maps) << error;
  ASSERT_TRUE(maps->WaitForMatched(1, 20s));
  for (int k = 0; k < 5; ++k) {
    msg::StaticMap m;
    m.robot_id("ghost_" + std::to_string(k));
    m.episode_id("e" + std::to_string(k));
    m.grid().resolution_m(0.05);
    ASSERT_TRUE(maps->Write(m));
  }
  ASSERT_TRUE(health.WaitFor([](const msg::Health& h) { return h.service() == "memory" && dds::CounterIn(h, "episodes") >= 5; }))
      << "the memory did not take the maps";
  EXPECT_EQ(memory->Stop(), 0);  // a clean stop saves every tenant that has something to save
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(state_dir)) files.push_back(e.path().filename().string());
  EXPECT_TRUE(files.empty()) << files.size() << " state files, the first " << files.front();
}

}  // namespace
}  // namespace mnemo
