#include "memory.h"

#include <cstdio>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "centroid_refiner.h"
#include "memory_store.h"
#include "perception_metrics.h"
#include "test_support.h"

namespace mnemo::memory {
namespace {

// 64x48 frame, camera frame = world frame (identity pose), 2 m everywhere, 1.5 m in a patch.
struct TestFrame {
  std::vector<uint16_t> depth = std::vector<uint16_t>(64 * 48, 2000);
  FrameView view;
  TestFrame() {
    view.width = 64;
    view.height = 48;
    view.fx = view.fy = 50;
    view.cx = 31.5;
    view.cy = 23.5;
    view.depth = depth.data();
  }
};

std::vector<Furniture> OneTable() {
  return {{"table_1", "DiningTable", "kitchen_1", Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 0.8)), false, false},
          {"fridge_1", "Fridge", "kitchen_1", Eigen::AlignedBox3d(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(3, 1, 1.8)), true, false}};
}

TEST(Memory, StartsFromTheStaticMap) {
  Memory m;
  m.Reset(OneTable());
  ASSERT_EQ(m.entities().size(), 2u);
  const Entity* f = m.FindByName("fridge_1");
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->is_static);
  EXPECT_EQ(f->state, EntityState::kClosed);
  EXPECT_EQ(m.version(), 0u);
}

TEST(Memory, EachOperationAndUnprojection) {
  Memory m;
  m.Reset(OneTable());
  TestFrame f;
  std::vector<Op> ops;
  std::string error;
  ASSERT_TRUE(ParseOps("Add (31,23):Mug, on table_1", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error)) << error;
  const uint32_t id = ops[0].id;
  const Entity* e = m.Find(id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->name, "mug_" + std::to_string(id));
  EXPECT_EQ(e->target, "table_1");
  // (31,23) at 2 m: ((31 - 31.5) * 2 / 50, (23 - 23.5) * 2 / 50, 2).
  EXPECT_NEAR(e->centroid.x(), -0.02, 1e-9);
  EXPECT_NEAR(e->centroid.z(), 2.0, 1e-9);
  EXPECT_EQ(m.version(), 1u);

  ASSERT_TRUE(ParseOps("Update " + std::to_string(id) + " (0,0):Cup, held", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error)) << error;
  EXPECT_EQ(m.Find(id)->category, "Cup");
  EXPECT_EQ(m.Find(id)->state, EntityState::kHeld);
  ASSERT_TRUE(ParseOps("Update 2 (5,5):Fridge, open", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error)) << error;
  EXPECT_EQ(m.FindByName("fridge_1")->state, EntityState::kOpen);
  ASSERT_TRUE(ParseOps("No updates", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error));
  EXPECT_EQ(m.version(), 3u);  // No updates changes nothing
  ASSERT_TRUE(ParseOps("Remove " + std::to_string(id), &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error));
  EXPECT_FALSE(m.Find(id));
}

TEST(Memory, ARejectedBatchChangesNothing) {
  Memory m;
  m.Reset(OneTable());
  TestFrame f;
  f.depth[10 * 64 + 10] = 0;  // invalid depth at (10,10)
  const struct {
    const char* text;
    const char* why;
  } cases[] = {
      {"Add (1,1):Mug\nRemove 77", "no entity 77"},
      {"Add (1,1):Mug\nAdd (64,1):Cup", "off the"},
      {"Add (1,1):Mug\nAdd (10,10):Cup", "no valid depth"},
      {"Add (1,1):Mug\nRemove 1", "static map"},
      {"Add (1,1):Mug, on sofa_9", "not in memory"},
      {"Add (1,1):Mug\nUpdate 1 (1,1):Sofa", "cannot become"},
  };
  for (const auto& c : cases) {
    std::vector<Op> ops;
    std::string error;
    ASSERT_TRUE(ParseOps(c.text, &ops, &error)) << c.text << ": " << error;
    EXPECT_FALSE(m.Apply(&ops, f.view, &error)) << c.text;
    EXPECT_NE(error.find(c.why), std::string::npos) << c.text << " -> " << error;
    EXPECT_EQ(m.entities().size(), 2u) << c.text;
    EXPECT_EQ(m.version(), 0u);
  }
}

TEST(CentroidRefiner, BeatsTheRunningMeanWithTenPercentOutliers) {
  uint64_t s = 12345;
  auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) / 9007199254740992.0;
  };
  auto normal = [&] { return std::sqrt(-2 * std::log(1 - uniform())) * std::cos(6.2831853 * uniform()); };
  double se_c = 0, se_m = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Vector3d truth(uniform() * 5, uniform() * 5, 0.9);
    std::vector<PointObservation> obs;
    for (int k = 0; k < 20; ++k) {
      Eigen::Vector3d p = truth + 0.02 * Eigen::Vector3d(normal(), normal(), normal());
      if (k % 10 == 3) p = truth + Eigen::Vector3d(0.5 + uniform() * 0.5, -0.3, 0.2);  // 10% outliers
      obs.push_back({p, 0.02});
    }
    se_c += (RefineCentroid(obs, {}).centroid - truth).squaredNorm();
    se_m += (MeanCentroid(obs) - truth).squaredNorm();
  }
  EXPECT_LT(std::sqrt(se_c / trials), 0.7 * std::sqrt(se_m / trials));
  // Huber too, and a support prior pulls the height to the surface.
  std::vector<PointObservation> obs = {{{1, 1, 1.0}, 0.05}, {{1, 1, 1.1}, 0.05}};
  RefineOptions o;
  o.loss = RefineOptions::Loss::kHuber;
  o.support_prior = true;
  o.support_z = 0.85;
  o.support_sigma = 0.01;
  const auto r = RefineCentroid(obs, o);
  EXPECT_TRUE(r.usable);
  EXPECT_NEAR(r.centroid.z(), 0.85, 0.02);
}

TEST(MemoryStore, RestartResumesWhereItWasAndRefusesBadFiles) {
  Memory m;
  m.Reset(OneTable());
  TestFrame f;
  std::vector<Op> ops;
  std::string error;
  ASSERT_TRUE(ParseOps("Add (31,23):Mug, on table_1\nUpdate 2 (5,5):Fridge, open", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error));
  const std::string path = test::TempDir("memstore") + "/robot_0.memory.pb";
  ASSERT_TRUE(SaveMemory(path, m, {"robot_0", "ep1", 77}, &error)) << error;
  Memory back;
  StoredMemory meta;
  ASSERT_TRUE(LoadMemory(path, "robot_0", &back, &meta, &error)) << error;
  EXPECT_EQ(meta.episode_id, "ep1");
  EXPECT_EQ(meta.frame_seq, 77u);
  EXPECT_EQ(back.version(), m.version());
  EXPECT_EQ(back.next_id(), m.next_id());
  ASSERT_EQ(back.entities().size(), m.entities().size());
  EXPECT_EQ(back.FindByName("mug_3")->centroid, m.FindByName("mug_3")->centroid);
  EXPECT_EQ(back.FindByName("fridge_1")->state, EntityState::kOpen);
  // New ids continue after the restored ones.
  ASSERT_TRUE(ParseOps("Add (1,1):Cup", &ops, &error));
  ASSERT_TRUE(back.Apply(&ops, f.view, &error));
  EXPECT_EQ(ops[0].id, 4u);

  FILE* junk = std::fopen((path + ".junk").c_str(), "w");
  std::fputs("not a protobuf at all, not even close", junk);
  std::fclose(junk);
  Memory untouched;
  untouched.Reset(OneTable());
  EXPECT_FALSE(LoadMemory(path + ".junk", "robot_0", &untouched, &meta, &error));
  EXPECT_NE(error.find(".junk"), std::string::npos);
  EXPECT_EQ(untouched.entities().size(), 2u);
  EXPECT_FALSE(LoadMemory(path + ".missing", "robot_0", &untouched, &meta, &error));
  // Another robot's file is not this robot's memory.
  EXPECT_FALSE(LoadMemory(path, "robot_1", &untouched, &meta, &error));
  EXPECT_NE(error.find("robot_0"), std::string::npos) << error;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// A bit flip that would still parse is caught by the checksum; the file is moved aside (never
// overwritten) and the last good copy is resumed instead.
TEST(MemoryStore, CorruptFilesAreQuarantinedAndTheLastGoodCopyIsUsed) {
  Memory m;
  m.Reset(OneTable());
  TestFrame f;
  std::vector<Op> ops;
  std::string error;
  const std::string dir = test::TempDir("memstore_q");
  const std::string path = dir + "/robot_0.memory.pb";
  ASSERT_TRUE(SaveMemory(path, m, {"robot_0", "ep1", 1}, &error)) << error;  // becomes .prev
  ASSERT_TRUE(ParseOps("Add (31,23):Mug, on table_1", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error));
  ASSERT_TRUE(SaveMemory(path, m, {"robot_0", "ep1", 2}, &error)) << error;
  std::string bytes = ReadAll(path);
  bytes[bytes.size() - 20] ^= 0x10;  // inside a double: still parses as a protobuf
  WriteAll(path, bytes);
  Memory back;
  StoredMemory meta;
  EXPECT_FALSE(LoadMemory(path, "robot_0", &back, &meta, &error));
  EXPECT_NE(error.find("checksum"), std::string::npos) << error;
  std::vector<RecoveryNote> notes;
  ASSERT_TRUE(LoadOrRecover(path, "robot_0", &back, &meta, &notes));
  EXPECT_EQ(meta.frame_seq, 1u) << "the last good copy";
  ASSERT_GE(notes.size(), 2u);
  EXPECT_TRUE(notes[0].quarantined);
  EXPECT_NE(notes[0].text.find("moved aside"), std::string::npos) << notes[0].text;
  EXPECT_FALSE(notes[1].quarantined);
  // The corrupt bytes are kept, under another name, untouched.
  bool kept = false;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().string().find(".quarantined.") != std::string::npos) kept = ReadAll(entry.path().string()) == bytes;
  }
  EXPECT_TRUE(kept);
}

// Contents are validated, not only parsed: a 1e300 centroid or a duplicate id is refused.
TEST(MemoryStore, ImplausibleContentsAreRefused) {
  const std::string dir = test::TempDir("memstore_v");
  const std::string path = dir + "/robot_0.memory.pb";
  std::string error;
  Memory huge;
  std::vector<Furniture> far = OneTable();
  far[0].box = Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e7, 1, 1));
  huge.Reset(far);
  ASSERT_TRUE(SaveMemory(path, huge, {"robot_0", "ep", 0}, &error));
  Memory back;
  StoredMemory meta;
  EXPECT_FALSE(LoadMemory(path, "robot_0", &back, &meta, &error));
  EXPECT_NE(error.find("bad box"), std::string::npos) << error;
}

TEST(PerceptionMetrics, MatchesByNameAndDistanceOneToOne) {
  Memory m;
  m.Reset(OneTable());
  TestFrame f;
  std::vector<Op> ops;
  std::string error;
  // Entities at ~(x, y, 2): two mugs and a cup.
  ASSERT_TRUE(ParseOps("Add (31,23):Mug, on table_1\nAdd (40,23):Mug\nAdd (20,23):Cup", &ops, &error));
  ASSERT_TRUE(m.Apply(&ops, f.view, &error));
  const Eigen::Vector3d mug1 = m.Find(ops[0].id)->centroid, mug2 = m.Find(ops[1].id)->centroid;
  std::vector<GroundTruthObject> gt = {
      {"mug_1", "Mug", mug1 + Eigen::Vector3d(0.1, 0, 0), "on", "table_1"},  // matched, edge right
      {"mug_2", "Mug", mug2 + Eigen::Vector3d(0.6, 0, 0), "on", "table_1"},  // too far
      {"apple_1", "Apple", mug2, "on", "table_1"},                           // wrong name
  };
  const auto s = ScoreGraph(m, gt);
  EXPECT_EQ(s.tp_nodes, 1);
  EXPECT_EQ(s.pred_nodes, 3);
  EXPECT_EQ(s.gt_nodes, 3);
  EXPECT_NEAR(s.node_precision(), 1.0 / 3, 1e-9);
  EXPECT_EQ(s.tp_edges, 1);
  EXPECT_EQ(s.pred_edges, 1);
  EXPECT_EQ(s.gt_edges, 3);
  MetricsOverTime t;
  t.Add(s);
  t.Add(GraphScores{});  // nothing to score: skipped
  EXPECT_EQ(t.steps(), 1);
  EXPECT_NEAR(t.node_f1(), s.node_f1(), 1e-12);
}

}  // namespace
}  // namespace mnemo::memory
