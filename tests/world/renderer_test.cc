#include "world/renderer.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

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
  ASSERT_TRUE(DetectorOptions::Preset("gt", &gt));
  Rng rng(1);
  std::vector<uint16_t> mask;
  const auto dets = Detect(w, r.ids(), f, r.camera(), w.CameraPose(), gt, rng, &mask);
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
  DetectorOptions unknown;
  EXPECT_FALSE(DetectorOptions::Preset("psychic", &unknown));
}

// Faults are a property of the home (seed), the instance and the viewpoint: the same view gives
// the same detections; another home's detector fails elsewhere. Rates are measured over homes.
struct Views {
  Home h = TinyHome();
  World w{h};
  Renderer r{h, CameraModel::Kinect(640, 480)};
  RenderedFrame near_f, near2_f, far_f;
  Eigen::Isometry3d near_pose, near2_pose, far_pose;
  Views() {
    near_pose = w.CameraPose(RobotPose{Eigen::Vector2d(2.2, 2.0), 0.0});   // mug ~1.1 m
    near2_pose = w.CameraPose(RobotPose{Eigen::Vector2d(2.22, 2.01), 0.01});  // the same viewpoint cell
    far_pose = w.CameraPose(RobotPose{Eigen::Vector2d(0.3, 2.0), 0.0});   // mug ~3 m
    r.Render(w, near_pose, &near_f);
    r.Render(w, near2_pose, &near2_f);
    r.Render(w, far_pose, &far_f);
  }
  std::vector<Detection> Run(const RenderedFrame& f, const Eigen::Isometry3d& pose, const DetectorOptions& o, Rng& rng) {
    std::vector<uint16_t> mask;
    return Detect(w, r.ids(), f, r.camera(), pose, o, rng, &mask);
  }
};

const Detection* Of(const std::vector<Detection>& dets, int object) {
  for (const auto& d : dets) {
    if (d.object == object) return &d;
  }
  return nullptr;
}

TEST(Detector, MissesGrowWithDistanceAndPersistWithinAViewpoint) {
  Views v;
  DetectorOptions o;
  o.phantoms_per_room = 0;
  Rng rng(2);
  int near_hits = 0, far_hits = 0, same = 0;
  constexpr int kHomes = 400;
  for (int k = 0; k < kHomes; ++k) {
    o.seed = k;
    const auto da = v.Run(v.near_f, v.near_pose, o, rng), db = v.Run(v.near2_f, v.near2_pose, o, rng);
    const auto df = v.Run(v.far_f, v.far_pose, o, rng);
    const auto *a = Of(da, 0), *b = Of(db, 0);
    near_hits += a != nullptr;
    far_hits += Of(df, 0) != nullptr;
    same += (a != nullptr) == (b != nullptr) && (!a || a->label == b->label);
  }
  EXPECT_GT(near_hits, 0.80 * kHomes);
  EXPECT_LT(far_hits, near_hits - 0.15 * kHomes);
  EXPECT_EQ(same, kHomes) << "a miss or a confusion must persist over neighbouring frames";
  // Repeating one frame changes nothing but the score's noise.
  o.seed = 7;
  const auto x = v.Run(v.near_f, v.near_pose, o, rng), y = v.Run(v.near_f, v.near_pose, o, rng);
  ASSERT_EQ(x.size(), y.size());
  for (size_t i = 0; i < x.size(); ++i) EXPECT_EQ(x[i].label, y[i].label);
}

TEST(Detector, ConfusionsArePerInstanceAndAlwaysTheSameLookAlike) {
  Views v;
  DetectorOptions o;
  o.phantoms_per_room = 0;
  o.miss_near = o.miss_far = o.small_miss = o.occlusion_miss = 0;
  Rng rng(3);
  int hits = 0, cups = 0, other = 0;
  double score_right = 0, score_confused = 0;
  for (int k = 0; k < 800; ++k) {
    o.seed = k;
    const auto dets = v.Run(v.near_f, v.near_pose, o, rng);
    const auto* d = Of(dets, 0);
    if (!d) continue;
    ++hits;
    if (d->label == "Cup") {
      ++cups;
      score_confused += d->score;
    } else if (d->label == "Mug") {
      score_right += d->score;
    } else {
      ++other;
    }
  }
  ASSERT_GT(hits, 700);
  EXPECT_NEAR(static_cast<double>(cups) / hits, o.confusion, 0.04);
  EXPECT_EQ(other, 0);  // a mug is confused only with its look-alike
  // The score is informative: confused detections score lower on average.
  EXPECT_LT(score_confused / std::max(cups, 1), score_right / (hits - cups) - 0.1);
}

// A failed pick's close look is a detector pass of its own: it mostly names the object, but errs
// the way the detector does (its look-alike, never a third label; sometimes nothing), with draws
// that do not repeat the frames' (another viewpoint). The ground-truth detector is always right.
TEST(Detector, TheCloseLookErrsLikeTheDetectorWithDrawsOfItsOwn) {
  Views v;
  DetectorOptions gt;
  ASSERT_TRUE(DetectorOptions::Preset("gt", &gt));
  EXPECT_EQ(CloseLook(v.w, 0, v.near_pose, gt), "Mug");
  EXPECT_EQ(CloseLook(v.w, -1, v.near_pose, gt), "");
  DetectorOptions o;
  o.phantoms_per_room = 0;
  o.miss_near = o.miss_far = o.small_miss = o.occlusion_miss = 0;
  Rng rng(4);
  int cups = 0, misses = 0, other = 0, both_confused = 0, frame_confused = 0;
  constexpr int kHomes = 800;
  for (int k = 0; k < kHomes; ++k) {
    o.seed = k;
    const std::string look = CloseLook(v.w, 0, v.near_pose, o);
    cups += look == "Cup";
    misses += look.empty();
    other += !look.empty() && look != "Cup" && look != "Mug";
    const auto dets = v.Run(v.near_f, v.near_pose, o, rng);
    const auto* d = Of(dets, 0);
    if (d && d->label == "Cup") {
      ++frame_confused;
      both_confused += look == "Cup";
    }
  }
  EXPECT_EQ(misses, 0);  // miss_near = 0
  EXPECT_EQ(other, 0);
  EXPECT_NEAR(static_cast<double>(cups) / kHomes, o.confusion, 0.04);
  // Independent draws from the same per-instance confusability: a frame's confusion makes the
  // look's likelier (the instance is a confusable one), but far from certain.
  ASSERT_GT(frame_confused, 30);
  EXPECT_LT(both_confused, 0.6 * frame_confused);
  o.miss_near = 0.5;
  misses = 0;
  for (int k = 0; k < kHomes; ++k) {
    o.seed = k;
    misses += CloseLook(v.w, 0, v.near_pose, o).empty();
  }
  EXPECT_NEAR(static_cast<double>(misses) / kHomes, 0.5, 0.06);
}

TEST(Detector, MasksBleedOntoTheirSurroundings) {
  Views v;
  DetectorOptions o;
  o.phantoms_per_room = 0;
  o.miss_near = o.miss_far = o.small_miss = o.occlusion_miss = 0;
  o.bleed_share = 1.0;
  Rng rng(4);
  std::vector<uint16_t> mask;
  const auto dets = Detect(v.w, v.r.ids(), v.near_f, v.r.camera(), v.near_pose, o, rng, &mask);
  const auto* d = Of(dets, 0);
  ASSERT_TRUE(d);
  int own = 0, bled = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] != d->mask_value) continue;
    (v.r.ids().ObjectOf(v.near_f.instance[i]) == 0 ? own : bled) += 1;
  }
  EXPECT_GT(own, 20);
  EXPECT_GT(bled, 50) << "the rim lies on the table and the wall, not on the mug";
}

TEST(Detector, PhantomsSitAtFixedPlacesOfTheHome) {
  Views v;
  DetectorOptions o;
  o.phantoms_per_room = 6;
  o.phantom_rate = 1.0;
  o.seed = 11;
  const auto sites = PhantomSites(v.h, o);
  ASSERT_EQ(sites.size(), 6u);
  const auto again = PhantomSites(v.h, o);
  for (size_t k = 0; k < sites.size(); ++k) EXPECT_EQ(sites[k].position, again[k].position);
  // Seen from two poses, a phantom back-projects to the same site.
  Rng rng(5);
  int found = 0;
  for (const auto& [f, pose] : {std::pair{&v.near_f, v.near_pose}, std::pair{&v.far_f, v.far_pose}}) {
    std::vector<uint16_t> mask;
    const auto dets = Detect(v.w, v.r.ids(), *f, v.r.camera(), pose, o, rng, &mask);
    for (const auto& d : dets) {
      if (d.object >= 0) continue;
      const int u = (d.u_min + d.u_max) / 2, vv = (d.v_min + d.v_max) / 2;
      const double z = f->depth_mm[vv * f->width + u] * 0.001;
      const auto& cam = v.r.camera();
      const Eigen::Vector3d p = pose * Eigen::Vector3d((u - cam.cx) * z / cam.fx, (vv - cam.cy) * z / cam.fy, z);
      double best = 1e9;
      for (const auto& s : sites) best = std::min(best, (s.position - p).norm());
      EXPECT_LT(best, 0.25);  // the patch lies on the surface under the site, seen at an angle
      ++found;
    }
  }
  EXPECT_GT(found, 0) << "no phantom site in view of either pose";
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

// ApplyDepthNoise's kernels approximate where they cannot change the millimetre: each one's frames
// must be bit for bit those of the plain formula on Rng::Normal's draws, near and far, with noise
// models strong enough to put many values near a rounding boundary and against the clamp, and
// invalid pixels scattered so that the vector kernel's batches and tails fall everywhere.
TEST(Noise, EveryDepthNoiseKernelIsBitIdenticalToTheNormalsItStandsFor) {
  using detail::NoiseKernel;
  int kernels_run = 0;
  for (const auto kernel : {NoiseKernel::kPortable, NoiseKernel::kAvx2, NoiseKernel::kAvx512, NoiseKernel::kAuto}) {
    Rng pick(11);
    for (const auto& [a, b] : {std::pair{1.2, 1.9}, std::pair{40.0, 400.0}, std::pair{0.001, 0.0}, std::pair{1e4, 0.0}}) {
      NoiseOptions o;
      o.depth_sigma_a_mm = a;
      o.depth_sigma_b_mm = b;
      std::vector<uint16_t> depth(200001);
      for (auto& v : depth) v = pick.Bernoulli(0.1) ? 0 : static_cast<uint16_t>(pick.Int(1, 12000));
      depth[0] = 1;
      depth[1] = 65535;
      depth[2] = 65534;
      std::vector<uint16_t> expected = depth;
      Rng reference(7), tested(7);
      for (auto& d : expected) {
        if (d == 0) continue;
        const double z = d * 0.001;
        const double sigma = a + b * (z - 0.4) * (z - 0.4);
        d = static_cast<uint16_t>(std::clamp(d + reference.Normal(0.0, sigma), 1.0, 65535.0) + 0.5);
      }
      if (!detail::ApplyDepthNoiseWith(kernel, o, tested, &depth)) break;  // not on this CPU
      EXPECT_EQ(depth, expected) << "kernel " << static_cast<int>(kernel) << ", sigma " << a << " + " << b << " (z - 0.4)^2";
      EXPECT_EQ(tested.state(), reference.state());  // the same draws, no more, no fewer
      if (a == 1.2) ++kernels_run;
    }
  }
  EXPECT_GE(kernels_run, 2);  // the portable kernel and the one ApplyDepthNoise picks, at least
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

// The AVX2 raster kernel writes every pixel's colour, depth and instance id bit for bit as the
// portable one does, on the views of real tours (near walls, through doors, opened containers),
// at odd sizes so that triangles end in every remainder of four rows.
TEST(Renderer, EveryRasterKernelWritesTheSameBits) {
  int frames = 0;
  for (const RasterKernel kernel : {RasterKernel::kAvx2, RasterKernel::kAvx512}) {
    for (uint64_t seed : {2ull, 9ull}) {
      World w(GenerateHome(seed));
      const auto tour = w.Execute({Skill::kExplore, {w.home().rooms[0].id}});
      ASSERT_TRUE(tour.success);
      // 161x121: rows left over after the eight- and four-row passes, and odd widths.
      for (const auto& [width, height] : {std::pair{320, 240}, std::pair{161, 121}}) {
        const CameraModel cam = CameraModel::Kinect(width, height);
        Renderer portable(w.home(), cam, RasterKernel::kPortable), fast(w.home(), cam, kernel);
        if (!fast.kernel_available()) continue;  // not on this CPU
        RenderedFrame a, b;
        for (size_t k = 0; k < tour.views.size(); k += 2) {
          const auto pose = w.CameraPose(tour.views[k]);
          portable.Render(w, pose, &a);
          fast.Render(w, pose, &b);
          const std::string at = "kernel " + std::to_string(static_cast<int>(kernel)) + ", seed " + std::to_string(seed) +
                                 ", view " + std::to_string(k) + ", " + std::to_string(width) + "x" + std::to_string(height);
          ASSERT_EQ(a.rgb, b.rgb) << at;
          ASSERT_EQ(a.depth_mm, b.depth_mm) << at;
          ASSERT_EQ(a.instance, b.instance) << at;
          ++frames;
        }
      }
    }
  }
  if (frames == 0) GTEST_SKIP() << "no vector kernel on this CPU";
  EXPECT_GT(frames, 20);
}

}  // namespace
}  // namespace mnemo::world
