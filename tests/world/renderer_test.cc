#include "world/renderer.h"

#include <cmath>

#include <gtest/gtest.h>

#include "world/detector.h"
#include "world/raycast.h"

namespace mnemo::world {
namespace {

// One 6 x 4 m room; a table (1 x 1 x 0.8 m) whose near face is 2 m in front of a robot at
// (1, 2) looking +x; a mug on it; a second mug far away on a shelf at the back wall.
Home TinyHome() {
  Home h;
  h.bounds = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(6, 4));
  h.rooms.push_back({"kitchen_1", RoomType::kKitchen, h.bounds});
  h.furniture.push_back({"dining_table_1", "DiningTable", 0,
                         Eigen::AlignedBox3d(Eigen::Vector3d(3.0, 1.5, 0.0), Eigen::Vector3d(4.0, 2.5, 0.8)), 0.0,
                         ReceptacleKind::kSurface, false});
  h.furniture.push_back({"shelving_unit_1", "ShelvingUnit", 0,
                         Eigen::AlignedBox3d(Eigen::Vector3d(5.5, 0.2, 0.0), Eigen::Vector3d(5.9, 1.0, 0.9)), M_PI,
                         ReceptacleKind::kSurface, false});
  h.objects.push_back({"mug_1", "Mug", Eigen::Vector3d(0.1, 0.1, 0.1)});
  h.objects.push_back({"mug_2", "Mug", Eigen::Vector3d(0.1, 0.1, 0.1)});
  h.initial.push_back({0, Relation::kOn, Eigen::Vector3d(3.3, 2.0, 0.85)});
  h.initial.push_back({1, Relation::kOn, Eigen::Vector3d(5.7, 0.6, 0.95)});
  h.initially_open = {false, false};
  h.walls.push_back({Eigen::AlignedBox3d(Eigen::Vector3d(6.0, 0.0, 0.0), Eigen::Vector3d(6.1, 4.0, 2.5))});
  h.grid = OccupancyGrid(Eigen::Vector2d(0, 0), 0.05, 120, 80);
  h.start = Eigen::Vector2d(1.0, 2.0);
  return h;
}

TEST(Renderer, DepthIsAxialMillimetresAndInstancesAreLabelled) {
  const Home h = TinyHome();
  WorldOptions o;
  o.camera_pitch = 0.0;  // level camera: the optical axis is horizontal
  o.camera_height = 0.5;
  World w(h, o);
  Renderer r(h, CameraModel::Kinect(320, 240));
  RenderedFrame f;
  r.Render(w, w.CameraPose(), &f);
  const int c = 120 * 320 + 160;
  EXPECT_EQ(r.ids().FurnitureOf(f.instance[c]), 0);
  EXPECT_NEAR(f.depth_mm[c], 2000, 2);  // the table's near face, 2 m ahead
  // Axial depth: a pixel off-centre on the same plane reads the same depth.
  EXPECT_NEAR(f.depth_mm[120 * 320 + 200], 2000, 2);
  // Far wall (5 m) straight ahead above the table.
  EXPECT_NEAR(f.depth_mm[40 * 320 + 160], 5000, 5);
  int mug_pixels = 0;
  for (auto id : f.instance) mug_pixels += r.ids().ObjectOf(id) == 0;
  EXPECT_GT(mug_pixels, 20);
}

TEST(Renderer, BeyondRangeIsInvalidAndNothingBehindTheCameraShows) {
  const Home h = TinyHome();
  WorldOptions o;
  o.camera_pitch = 0.0;
  World w(h, o);
  CameraModel cam = CameraModel::Kinect(160, 120);
  cam.max_depth_m = 1.5;  // everything is farther
  Renderer r(h, cam);
  RenderedFrame f;
  RobotPose back{Eigen::Vector2d(2.5, 2.0), M_PI};  // looking away from the table
  r.Render(w, w.CameraPose(back), &f);
  for (size_t i = 0; i < f.depth_mm.size(); ++i) {
    EXPECT_EQ(r.ids().FurnitureOf(f.instance[i]), -1);
    EXPECT_TRUE(f.depth_mm[i] == 0 || f.depth_mm[i] <= 1500);
  }
}

TEST(Detector, GroundTruthSeesExactlyTheVisibleObjects) {
  const Home h = TinyHome();
  World w(h);
  Renderer r(h, CameraModel::Kinect(640, 480));
  RenderedFrame f;
  r.Render(w, w.CameraPose(), &f);
  DetectorOptions gt;
  gt.faults = false;
  Rng rng(1);
  std::vector<uint16_t> mask;
  const auto dets = Detect(w, r.ids(), f, gt, rng, &mask);
  ASSERT_GE(dets.size(), 1u);
  EXPECT_EQ(dets[0].label, "Mug");
  EXPECT_EQ(dets[0].object, 0);
  int masked = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] == dets[0].mask_value) {
      ++masked;
      EXPECT_EQ(r.ids().ObjectOf(f.instance[i]), 0);
    }
  }
  EXPECT_GT(masked, 0);
}

TEST(Detector, FaultyDetectorMissesFarObjectsMoreAndConfusesSimilarOnes) {
  const Home h = TinyHome();
  World w(h);
  Renderer r(h, CameraModel::Kinect(640, 480));
  RenderedFrame near_f, far_f;
  r.Render(w, w.CameraPose(RobotPose{Eigen::Vector2d(2.2, 2.0), 0.0}), &near_f);  // mug ~1.1 m
  r.Render(w, w.CameraPose(RobotPose{Eigen::Vector2d(0.3, 2.0), 0.0}), &far_f);   // mug ~3 m
  DetectorOptions faulty;
  faulty.spurious_per_frame = 0;
  Rng rng(2);
  std::vector<uint16_t> mask;
  int near_hits = 0, far_hits = 0, cups = 0;
  constexpr int kTrials = 400;
  for (int k = 0; k < kTrials; ++k) {
    for (const auto& d : Detect(w, r.ids(), near_f, faulty, rng, &mask)) {
      if (d.object == 0) {
        ++near_hits;
        cups += d.label == "Cup";
      }
    }
    for (const auto& d : Detect(w, r.ids(), far_f, faulty, rng, &mask)) far_hits += d.object == 0;
  }
  EXPECT_GT(near_hits, 0.85 * kTrials);
  EXPECT_LT(far_hits, near_hits - 0.15 * kTrials);
  EXPECT_NEAR(static_cast<double>(cups) / near_hits, 0.10, 0.05);
}

TEST(Detector, SpuriousDetectionsAppearAtTheConfiguredRate) {
  const Home h = TinyHome();
  World w(h);
  Renderer r(h, CameraModel::Kinect(320, 240));
  RenderedFrame f;
  r.Render(w, w.CameraPose(RobotPose{Eigen::Vector2d(2.2, 2.0), 0.0}), &f);
  DetectorOptions faulty;
  faulty.miss_near = faulty.miss_far = 0;
  faulty.spurious_per_frame = 1.0;
  Rng rng(3);
  std::vector<uint16_t> mask;
  int spurious = 0;
  for (int k = 0; k < 100; ++k) {
    for (const auto& d : Detect(w, r.ids(), f, faulty, rng, &mask)) spurious += d.object < 0;
  }
  EXPECT_GT(spurious, 50);  // a patch needs enough furniture pixels under it
}

TEST(Noise, DepthNoiseGrowsWithDistanceAsSpecified) {
  NoiseOptions o;
  Rng rng(4);
  for (double z : {1.0, 3.0}) {
    std::vector<uint16_t> d(20000, static_cast<uint16_t>(z * 1000));
    ApplyDepthNoise(o, rng, &d);
    double sum = 0, sq = 0;
    for (auto v : d) {
      sum += v;
      sq += static_cast<double>(v) * v;
    }
    const double mean = sum / d.size();
    const double sd = std::sqrt(sq / d.size() - mean * mean);
    const double expected = 1.2 + 1.9 * (z - 0.4) * (z - 0.4);
    EXPECT_NEAR(mean, z * 1000, 0.5);
    EXPECT_NEAR(sd, expected, 0.12 * expected + 0.3);
  }
  std::vector<uint16_t> invalid(10, 0);
  ApplyDepthNoise(o, rng, &invalid);
  for (auto v : invalid) EXPECT_EQ(v, 0);
}

}  // namespace
}  // namespace mnemo::world

namespace mnemo::world {
namespace {

// The rasteriser agrees with brute-force ray casting on real generated homes.
TEST(Renderer, AgreesWithRayCastingOnGeneratedHomes) {
  int compared = 0, agree = 0;
  for (uint64_t seed : {1ull, 4ull}) {
    World w(GenerateHome(seed));
    const CameraModel cam = CameraModel::Kinect(160, 120);
    Renderer r(w.home(), cam);
    const auto tour = w.Execute({Skill::kExplore, {w.home().rooms[0].id}});
    ASSERT_TRUE(tour.success);
    RenderedFrame f;
    std::vector<uint16_t> depth, inst;
    for (size_t k = 0; k < tour.views.size(); k += 3) {
      const auto pose = w.CameraPose(tour.views[k]);
      r.Render(w, pose, &f);
      RaycastDepth(w.home(), w, cam, r.ids(), pose, &depth, &inst);
      for (size_t i = 0; i < depth.size(); ++i) {
        ++compared;
        agree += std::abs(static_cast<int>(depth[i]) - static_cast<int>(f.depth_mm[i])) <= 10 && inst[i] == f.instance[i];
      }
    }
  }
  ASSERT_GT(compared, 10000);
  // Edges between surfaces may round either way; everything else must match.
  EXPECT_GT(static_cast<double>(agree) / compared, 0.98);
}

}  // namespace
}  // namespace mnemo::world
