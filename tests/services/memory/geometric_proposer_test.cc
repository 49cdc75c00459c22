// The geometric proposer on synthetic frames: camera frame = world frame (identity pose), a
// background 3 m away, objects drawn as depth patches with a detector mask.
#include "geometric_proposer.h"

#include <memory>
#include <set>

#include <gtest/gtest.h>

namespace mnemo::memory {
namespace {

struct Scene {
  int w = 160, h = 120;
  std::vector<uint16_t> depth, mask;
  std::vector<DetectionView> dets;
  FrameView view;
  uint64_t seq = 0;
  Scene() { Clear(); }
  void Clear() {
    depth.assign(w * h, 3000);
    mask.assign(w * h, 0);
    dets.clear();
    view.width = w;
    view.height = h;
    view.fx = view.fy = 100;
    view.cx = 79.5;
    view.cy = 59.5;
    view.depth = depth.data();
    view.seq = ++seq;
  }
  // A square patch at depth z (m) centred on pixel (u, v), detected as `label` unless hidden.
  void Object(const std::string& label, int u, int v, double z, int half = 8, bool detected = true) {
    const uint16_t mv = static_cast<uint16_t>(dets.size() + 1);
    for (int y = v - half; y <= v + half; ++y) {
      for (int x = u - half; x <= u + half; ++x) {
        depth[y * w + x] = static_cast<uint16_t>(z * 1000);
        if (detected) mask[y * w + x] = mv;
      }
    }
    if (detected) dets.push_back({label, 0.9f, u - half, v - half, u + half, v + half, mv});
  }
  // A detection of `label` whose mask (value mv) covers the box [u0, u1] x [v0, v1] at depth z (m).
  void Box(const std::string& label, int u0, int v0, int u1, int v1, double z, uint16_t mv) {
    for (int y = v0; y <= v1; ++y) {
      for (int x = u0; x <= u1; ++x) {
        depth[y * w + x] = static_cast<uint16_t>(z * 1000);
        mask[y * w + x] = mv;
      }
    }
    dets.push_back({label, 0.8f, u0, v0, u1, v1, mv});
  }
  // An occluder nearer the camera over a pixel region.
  void Occluder(int u, int v, double z, int half) {
    for (int y = v - half; y <= v + half; ++y) {
      for (int x = u - half; x <= u + half; ++x) depth[y * w + x] = static_cast<uint16_t>(z * 1000);
    }
  }
};

int Count(const std::vector<Op>& ops, OpKind k) {
  int n = 0;
  for (const auto& o : ops) n += o.kind == k;
  return n;
}

class ProposerTest : public ::testing::Test {
 protected:
  void SetUp() override { memory_.Reset({}); }
  FrameReport Step(GeometricProposer& p) {
    FrameReport r;
    std::string error;
    EXPECT_TRUE(p.ProcessFrame(&memory_, scene_.view, scene_.dets, scene_.mask.data(), &r, &error)) << error;
    return r;
  }
  Memory memory_;
  Scene scene_;
};

TEST_F(ProposerTest, AddsANewObjectThenStaysQuietWhileNothingChanges) {
  GeometricProposer p;
  scene_.Object("Mug", 80, 60, 1.5);
  const auto first = Step(p);
  ASSERT_EQ(Count(first.ops, OpKind::kAdd), 1);
  ASSERT_EQ(memory_.entities().size(), 1u);
  const Entity& e = memory_.entities().begin()->second;
  EXPECT_EQ(e.category, "Mug");
  // The camera sees the front: the centre is put half the apparent width (17 px at 1.5 m with
  // fx = 100 px: 0.255 m) further back.
  EXPECT_NEAR(e.centroid.z(), 1.5 + 0.5 * 0.255, 0.01);
  for (int k = 0; k < 3; ++k) {
    scene_.Clear();
    scene_.Object("Mug", 81, 60, 1.5);
    EXPECT_TRUE(Step(p).ops.empty());
  }
  EXPECT_EQ(memory_.entities().begin()->second.observations, 4u);
}

TEST_F(ProposerTest, AMovedObjectIsUpdatedNotDuplicated) {
  ProposerOptions o;
  o.depth_offset_share = 0;  // centroids on the visible surface, easier to check
  GeometricProposer p(o);
  scene_.Object("Mug", 80, 60, 1.5);
  Step(p);
  scene_.Clear();
  scene_.Object("Mug", 105, 60, 1.5);  // 0.375 m to the right: moved, within the gate
  const auto r = Step(p);
  EXPECT_EQ(Count(r.ops, OpKind::kUpdate), 1);
  EXPECT_EQ(Count(r.ops, OpKind::kAdd), 0);
  ASSERT_EQ(memory_.entities().size(), 1u);
  EXPECT_NEAR(memory_.entities().begin()->second.centroid.x(), 25.5 * 1.5 / 100, 0.02);
}

// A thin object (a 3-pixel-wide bat at 2 m) whose mask bleeds 3 pixels onto the wall 1 m behind
// it on both sides: two thirds of the mask's pixels are wall. Its interior, weighted by the
// distance to the mask's boundary, still says 2 m; every pixel alike says the wall.
TEST_F(ProposerTest, AThinObjectsInteriorOutweighsTheWiderRimOfBleed) {
  auto depth_after_views = [&](double interior_power) {
    ProposerOptions o;
    o.depth_offset_share = 0;
    o.mask_interior_power = interior_power;
    GeometricProposer p(o);
    memory_.Reset({});
    for (int view = 0; view < 3; ++view) {
      scene_.Clear();
      const uint16_t mv = 1;
      for (int y = 40; y <= 80; ++y) {
        for (int x = 76; x <= 84; ++x) {
          if (x >= 79 && x <= 81) scene_.depth[y * scene_.w + x] = 2000;  // the bat; the wall is at 3 m
          scene_.mask[y * scene_.w + x] = mv;
        }
      }
      scene_.dets.push_back({"BaseballBat", 0.8f, 76, 40, 84, 80, mv});
      Step(p);
    }
    EXPECT_EQ(memory_.entities().size(), 1u);
    return memory_.entities().empty() ? 0.0 : memory_.entities().begin()->second.centroid.z();
  };
  EXPECT_NEAR(depth_after_views(4), 2.0, 0.15);
  EXPECT_GT(depth_after_views(0), 2.4);  // the same mask with no interior weighting lands on the wall
}

// A partly occluded object comes out of the detector as two pieces of one label whose boxes
// touch. One-to-one association gives the known entity one piece; unfused, the other would become
// a second entity of the same object.
TEST_F(ProposerTest, TwoTouchingPiecesOfOneLabelAreOneObject) {
  auto entities_after = [&](int gap_px) {
    ProposerOptions o;
    o.fragment_gap_px = gap_px;
    GeometricProposer p(o);
    memory_.Reset({});
    for (int view = 0; view < 2; ++view) {
      scene_.Clear();
      // A 33 x 17 px book at 1.5 m (0.5 m wide), split at its middle column into two masks.
      scene_.Box("Book", 64, 52, 80, 68, 1.5, 1);
      scene_.Box("Book", 81, 52, 96, 68, 1.5, 2);
      Step(p);
    }
    return memory_.entities().size();
  };
  EXPECT_EQ(entities_after(3), 1u);
  EXPECT_EQ(entities_after(-1), 2u);  // fusion off: the second piece is a duplicate
  // Three pieces in a row, the middle one listed last (it joins the outer two): all three fuse,
  // and the centre is the whole book's (x = 0 on the optical axis), not its right two thirds'.
  {
    ProposerOptions o;
    o.depth_offset_share = 0;
    GeometricProposer p(o);
    memory_.Reset({});
    scene_.Clear();
    scene_.Box("Book", 58, 52, 69, 68, 1.5, 1);
    scene_.Box("Book", 81, 52, 101, 68, 1.5, 2);
    scene_.Box("Book", 70, 52, 80, 68, 1.5, 3);
    Step(p);
    ASSERT_EQ(memory_.entities().size(), 1u);
    EXPECT_NEAR(memory_.entities().begin()->second.centroid.x(), (79.5 - 79.5) * 1.5 / 100, 0.03);
  }
  // Two books of one label apart in the image stay two.
  GeometricProposer p;
  memory_.Reset({});
  scene_.Clear();
  scene_.Object("Book", 40, 60, 1.5);
  scene_.Object("Book", 120, 60, 1.5);
  Step(p);
  EXPECT_EQ(memory_.entities().size(), 2u);
}

// One mug whose first view came out as two detections apart in the image (a split the fragment
// fusion cannot join): two entities 0.4 m apart. The next whole view feeds one of them; the other,
// never seen apart from it again, is the same object and is merged into it. Two mugs seen side by
// side in two frames are two objects, and stay two when one of them is then missed.
TEST_F(ProposerTest, TwoEntitiesOfOneObjectAreMergedAndTwoObjectsAreNot) {
  auto entities_after = [&](double merge_gate_m, int frames_together) {
    ProposerOptions o;
    o.merge_gate_m = merge_gate_m;
    GeometricProposer p(o);
    memory_.Reset({});
    size_t after_split = 0;
    for (int k = 0; k < frames_together; ++k) {
      scene_.Clear();
      scene_.Object("Mug", 64, 60, 1.5);
      scene_.Object("Mug", 90, 60, 1.5);  // 26 px at 1.5 m: 0.39 m apart, boxes 8 px apart
      Step(p);
      after_split = memory_.entities().size();
    }
    EXPECT_EQ(after_split, 2u);  // never merged while both are in view
    scene_.Clear();
    scene_.Object("Mug", 77, 60, 1.5);  // one detection, between the two
    const auto r = Step(p);
    if (memory_.entities().size() == 1) {
      EXPECT_EQ(Count(r.ops, OpKind::kRemove), 1);  // the merge is in the op stream
      EXPECT_EQ(r.detection_entity.size(), 1u);
      EXPECT_EQ(r.detection_entity[0].second, memory_.entities().begin()->first);
    }
    return memory_.entities().size();
  };
  EXPECT_EQ(entities_after(0.5, 1), 1u);
  EXPECT_EQ(entities_after(0, 1), 2u);    // merging off: the other entity stands
  EXPECT_EQ(entities_after(0.5, 2), 2u);  // seen apart twice: two mugs
  EXPECT_EQ(entities_after(0.3, 1), 2u);  // farther apart than the gate
  // With a table under the left one only: the merged entity's centroid (between the two) is off
  // the table, and its relation follows it (an Update with no pixel: the refinement placed it)
  // without the frame being refused.
  GeometricProposer p;
  memory_.Reset({{"table_1", "DiningTable", "kitchen_1",
                  Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(-0.15, 1, 1.45)), false, false}});
  scene_.Clear();
  scene_.Object("Mug", 64, 60, 1.5);
  scene_.Object("Mug", 90, 60, 1.5);
  Step(p);
  std::set<std::string> before;
  for (const auto& [id, e] : memory_.entities()) before.insert(e.relation);
  EXPECT_EQ(before, (std::set<std::string>{"", "on"}));  // the table (static) has none, the left mug "on"
  scene_.Clear();
  scene_.Object("Mug", 77, 60, 1.5);
  Step(p);
  const Entity* mug = nullptr;
  for (const auto& [id, e] : memory_.entities()) {
    if (!e.is_static) {
      EXPECT_EQ(mug, nullptr) << "two mugs left";
      mug = &e;
    }
  }
  ASSERT_TRUE(mug);
  std::string relation, target;
  GeometricProposer::InferRelation(memory_, mug->centroid, &relation, &target);
  EXPECT_EQ(mug->relation, relation);
  EXPECT_EQ(mug->target, target);
}

// A bat beyond the sensor's range: its own pixels have no depth (0), and the depth its mask does
// hold is a 2-pixel rim of bleed onto a shelf edge 1.5 m away. Placing it there would put the bat
// metres from where it is; with no depth of its own it is no evidence of where it is.
TEST_F(ProposerTest, AnObjectWithNoDepthOfItsOwnIsNotPlacedOnItsBleed) {
  auto entities_with = [&](double min_valid_depth_share) {
    ProposerOptions o;
    o.min_valid_depth_share = min_valid_depth_share;
    GeometricProposer p(o);
    memory_.Reset({});
    scene_.Clear();
    scene_.Box("BaseballBat", 70, 30, 89, 89, 1.5, 1);  // 20 x 60 px mask, all of it at the edge's 1.5 m ...
    for (int y = 32; y <= 87; ++y) {
      for (int x = 72; x <= 87; ++x) scene_.depth[y * scene_.w + x] = 0;  // ... but its interior: out of range
    }
    Step(p);
    return memory_.entities().size();
  };
  EXPECT_EQ(entities_with(0.5), 0u);
  EXPECT_EQ(entities_with(0), 1u);  // unchecked: a bat on the shelf edge
}

// Four views call it a Cup with a low score (a look-alike confusion); two views from the same
// range call it a Mug with a high score. By votes per view the Cup wins; by the detector's
// confidence the Mug does.
TEST_F(ProposerTest, ConfidentViewsOutvoteMoreNumerousDoubtfulOnes) {
  auto category_with = [&](double power) {
    ProposerOptions o;
    o.label_score_power = power;
    GeometricProposer p(o);
    memory_.Reset({});
    for (int view = 0; view < 6; ++view) {
      scene_.Clear();
      scene_.Object(view % 3 == 0 ? "Mug" : "Cup", 80, 60, 2.0);
      scene_.dets.back().score = view % 3 == 0 ? 0.9f : 0.35f;
      Step(p);
    }
    EXPECT_EQ(memory_.entities().size(), 1u);
    return memory_.entities().empty() ? std::string() : memory_.entities().begin()->second.category;
  };
  EXPECT_EQ(category_with(0), "Cup");
  EXPECT_EQ(category_with(2), "Mug");
}

// A view whose box touches the image border shows part of the object: its centre lies towards
// the part in view. Once a whole view has placed the entity, such views do not move it.
TEST_F(ProposerTest, AViewCutByTheImageBorderDoesNotMoveAPlacedEntity) {
  auto x_after = [&](bool whole_views_place) {
    ProposerOptions o;
    o.depth_offset_share = 0;
    o.whole_views_place = whole_views_place;
    GeometricProposer p(o);
    memory_.Reset({});
    scene_.Clear();
    scene_.Object("Sofa", 80, 60, 2.0, 10);  // whole, centred on the optical axis: x = 0
    Step(p);
    for (int view = 0; view < 4; ++view) {
      scene_.Clear();
      // The same object seen cut at the left border: only its right part (x > 0.05 m) in view.
      scene_.Box("Sofa", 0, 50, 12, 70, 2.0, 1);
      // Pretend the camera moved left by the 0.8 m that puts the object's right part there:
      // x_world = x_cam + 0.57 (pixel 0..12 at 2 m: x_cam from -1.59 to -1.35 m).
      scene_.view.world_T_camera = Eigen::Isometry3d(Eigen::Translation3d(1.57, 0, 0));
      Step(p);
    }
    EXPECT_EQ(memory_.entities().size(), 1u);
    return memory_.entities().empty() ? 0.0 : memory_.entities().begin()->second.centroid.x();
  };
  EXPECT_NEAR(x_after(true), 0.0, 0.03);
  EXPECT_GT(x_after(false), 0.05);  // the partial views pulled it towards their part
}

TEST_F(ProposerTest, ACloserViewCorrectsTheLabel) {
  GeometricProposer p;
  scene_.Object("Cup", 80, 60, 2.4);  // far, mislabelled
  Step(p);
  ASSERT_EQ(memory_.entities().begin()->second.category, "Cup");
  bool relabelled = false;
  for (int k = 0; k < 2; ++k) {
    scene_.Clear();
    scene_.Object("Mug", 80, 60, 2.4);  // same place: seen as Mug from the same range...
    relabelled = relabelled || Count(Step(p).ops, OpKind::kUpdate) > 0;
  }
  EXPECT_TRUE(relabelled);
  EXPECT_EQ(memory_.entities().begin()->second.category, "Mug");
  EXPECT_EQ(memory_.entities().begin()->second.name, "mug_" + std::to_string(memory_.entities().begin()->first));
  EXPECT_EQ(memory_.entities().size(), 1u);
}

// Entity::confidence (what the step-success model reads): the detector's scores of the views that
// voted for the label, over all views' votes. Agreeing confident views rate high; a label the views
// split over, or low scores, rate low.
TEST_F(ProposerTest, TheLabelsConfidenceFallsWhenViewsDisagreeOrScoreLow) {
  GeometricProposer agree;
  for (int k = 0; k < 4; ++k) {
    scene_.Clear();
    scene_.Object("Mug", 80, 60, 1.5);  // score 0.9
    Step(agree);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  EXPECT_NEAR(memory_.entities().begin()->second.confidence, 0.9, 1e-3);

  memory_.Reset({});
  GeometricProposer split;
  for (const char* label : {"Cup", "Mug", "Mug"}) {
    scene_.Clear();
    scene_.Object(label, 80, 60, 1.5);
    Step(split);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  EXPECT_EQ(memory_.entities().begin()->second.category, "Mug");
  EXPECT_NEAR(memory_.entities().begin()->second.confidence, 0.9 * 2 / 3, 1e-3);

  memory_.Reset({});
  GeometricProposer weak;
  for (int k = 0; k < 3; ++k) {
    scene_.Clear();
    scene_.Object("Mug", 80, 60, 1.5);
    scene_.dets.back().score = 0.3f;  // what a phantom scores
    Step(weak);
  }
  EXPECT_NEAR(memory_.entities().begin()->second.confidence, 0.3, 1e-3);
}

// The robot's checks (planning::LabelModel) found that most entities it held as "TeddyBear" were
// pillows, and that "Vase" entities were often gone. With that model, a track whose views split
// between the two labels is a pillow (without it, the more numerous TeddyBear views win), its
// confidence is the views' share that turn out to be a pillow times the chance that something is
// there, a Vase needs a second sighting, and entities of the two confused labels merge.
TEST_F(ProposerTest, ALearnedLabelModelDecidesTheCategoryTheConfidenceAddsAndMerges) {
  auto model = std::make_shared<planning::LabelModel>();
  for (int k = 0; k < 16; ++k) {
    model->ObserveCheck("TeddyBear", false);
    model->ObserveTruth("TeddyBear", "Pillow");
    model->ObserveCheck("Pillow", false);
    model->ObserveTruth("Pillow", "Pillow");
    model->ObserveCheck("Vase", k % 4 != 0);  // 12 of 16 gone
  }
  const auto views = [&](GeometricProposer& p, std::vector<std::string> labels) {
    memory_.Reset({});
    for (const auto& label : labels) {
      scene_.Clear();
      scene_.Object(label, 80, 60, 1.5);
      Step(p);
    }
  };
  GeometricProposer plain;
  views(plain, {"TeddyBear", "Pillow", "TeddyBear"});
  ASSERT_EQ(memory_.entities().size(), 1u);
  EXPECT_EQ(memory_.entities().begin()->second.category, "TeddyBear");

  GeometricProposer learned;
  learned.SetLabelModel(model);
  views(learned, {"TeddyBear", "Pillow", "TeddyBear"});
  ASSERT_EQ(memory_.entities().size(), 1u);
  const Entity& e = memory_.entities().begin()->second;
  EXPECT_EQ(e.category, "Pillow");
  EXPECT_EQ(e.name, "pillow_" + std::to_string(e.id));
  // Two TeddyBear views each lend 16/20 of themselves to Pillow; the Pillow view all of itself.
  const double share = (2 * 16.0 / 20 + 1) / 3;
  EXPECT_NEAR(e.confidence, 0.9 * share * (1 - model->GoneRate("Pillow").value()), 1e-3);

  GeometricProposer doubtful;
  doubtful.SetLabelModel(model);
  memory_.Reset({});
  scene_.Clear();
  scene_.Object("Vase", 80, 60, 1.5);
  EXPECT_EQ(Count(Step(doubtful).ops, OpKind::kAdd), 0);  // gone 12 of 16 checks: wait for a second sighting
  scene_.Clear();
  scene_.Object("Vase", 80, 60, 1.5);
  EXPECT_EQ(Count(Step(doubtful).ops, OpKind::kAdd), 1);

  // Two entities, one per label, 0.39 m apart, seen apart once; then one view between them.
  const auto entities_after_split = [&](GeometricProposer& p, const char* left, const char* right) {
    memory_.Reset({});
    scene_.Clear();
    scene_.Object(left, 64, 60, 1.5);
    scene_.Object(right, 90, 60, 1.5);
    Step(p);
    EXPECT_EQ(memory_.entities().size(), 2u);
    scene_.Clear();
    scene_.Object(left, 77, 60, 1.5);
    Step(p);
    return memory_.entities().size();
  };
  GeometricProposer merging;
  merging.SetLabelModel(model);
  EXPECT_EQ(entities_after_split(merging, "TeddyBear", "Pillow"), 1u);
  GeometricProposer apart;
  apart.SetLabelModel(model);
  EXPECT_EQ(entities_after_split(apart, "TeddyBear", "Mug"), 2u);  // never found confused
  GeometricProposer unlearned;
  EXPECT_EQ(entities_after_split(unlearned, "TeddyBear", "Pillow"), 2u);
}

// Votes weigh a view by 1/distance: one view from 0.8 m outweighs two from 2.4 m, whichever
// came first. The camera moves towards the object (world z = 2.4 m) so the entity is the same.
TEST_F(ProposerTest, OneCloseViewOutweighsTwoFarOnesInEitherOrder) {
  for (const bool close_first : {false, true}) {
    memory_.Reset({});
    GeometricProposer p;
    auto view = [&](const std::string& label, bool close) {
      scene_.Clear();
      scene_.view.world_T_camera = Eigen::Isometry3d::Identity();
      scene_.view.world_T_camera.translation() = Eigen::Vector3d(0, 0, close ? 1.6 : 0.0);
      scene_.Object(label, 80, 60, close ? 0.8 : 2.4, close ? 24 : 8);  // the same 0.4 m object
      Step(p);
    };
    if (close_first) view("Mug", true);
    view("Cup", false);
    view("Cup", false);
    if (!close_first) view("Mug", true);
    ASSERT_EQ(memory_.entities().size(), 1u) << "close_first " << close_first;
    EXPECT_EQ(memory_.entities().begin()->second.category, "Mug") << "close_first " << close_first;
  }
  // Control: from the same distances, the two far views win over one more far view.
  memory_.Reset({});
  GeometricProposer q;
  for (const char* label : {"Cup", "Cup", "Mug"}) {
    scene_.Clear();
    scene_.Object(label, 80, 60, 2.4);
    FrameReport r;
    std::string error;
    ASSERT_TRUE(q.ProcessFrame(&memory_, scene_.view, scene_.dets, scene_.mask.data(), &r, &error)) << error;
  }
  EXPECT_EQ(memory_.entities().begin()->second.category, "Cup");
}

// A pick that failed because the look at the spot saw a pillow where the memory had a teddy
// bear: the entity is relabelled and renamed (the executor reads the category from the name), and
// the views that made the confusion do not flip it back.
TEST_F(ProposerTest, AFailedPicksLookAtTheSpotRelabelsAndRenamesTheEntity) {
  GeometricProposer p;
  for (int k = 0; k < 3; ++k) {
    scene_.Clear();
    scene_.Object("TeddyBear", 80, 60, 1.5);
    Step(p);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  const uint32_t id = memory_.entities().begin()->first;
  const std::string old_name = memory_.entities().begin()->second.name;
  ASSERT_EQ(old_name, "teddy_bear_" + std::to_string(id));
  const auto ops = p.ApplyFailedPick(&memory_, old_name, "Pillow");
  ASSERT_EQ(ops.size(), 1u);
  EXPECT_EQ(ops[0].kind, OpKind::kUpdate);
  EXPECT_EQ(ops[0].id, id);
  EXPECT_EQ(memory_.FindByName(old_name), nullptr);
  const Entity* e = memory_.FindByName("pillow_" + std::to_string(id));
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->category, "Pillow");
  for (int k = 0; k < 3; ++k) {
    scene_.Clear();
    scene_.Object("TeddyBear", 80, 60, 1.5);  // the detector keeps its confusion
    Step(p);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  EXPECT_EQ(memory_.entities().begin()->second.category, "Pillow");
  // Nothing to do for an unknown name, or when the look agrees with the memory.
  EXPECT_TRUE(p.ApplyFailedPick(&memory_, "unicorn_9", "Pillow").empty());
  EXPECT_TRUE(p.ApplyFailedPick(&memory_, e->name, "Pillow").empty());
}

// The planner asked to pick pillow_N; while the robot drove there, closer views re-voted the
// label and the memory renamed the entity teddy_bear_N. The pick's success still finds it (by its
// id) and the hand holds what the planner named: the memory does not lose what the robot carries.
TEST_F(ProposerTest, APickedEntityRenamedWhileThePickWasUnderWayIsHeldAsNamed) {
  ProposerOptions o;
  o.depth_offset_share = 0;
  GeometricProposer p(o);
  for (int k = 0; k < 2; ++k) {
    scene_.Clear();
    scene_.Object("Pillow", 80, 60, 2.0);
    Step(p);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  const uint32_t id = memory_.entities().begin()->first;
  const std::string asked = "pillow_" + std::to_string(id);
  ASSERT_EQ(memory_.entities().begin()->second.name, asked);
  for (int k = 0; k < 3; ++k) {
    scene_.Clear();
    scene_.Object("TeddyBear", 80, 60, 2.0);  // the same place, seen as its look-alike
    Step(p);
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  ASSERT_EQ(memory_.entities().begin()->second.name, "teddy_bear_" + std::to_string(id)) << "the scenario needs the rename";
  EXPECT_EQ(memory_.FindByName(asked), nullptr);
  EXPECT_EQ(memory_.FindActedOn(asked), &memory_.entities().begin()->second);
  const auto ops = p.ApplyAction(&memory_, "pick", {asked});
  ASSERT_EQ(ops.size(), 1u);
  const Entity& e = memory_.entities().begin()->second;
  EXPECT_EQ(e.state, EntityState::kHeld);
  EXPECT_EQ(e.category, "Pillow");
  EXPECT_EQ(e.name, asked);
  // Nothing is resolved for a name whose id the memory does not hold, or a furniture's name.
  EXPECT_EQ(memory_.FindActedOn("pillow_" + std::to_string(id + 100)), nullptr);
  EXPECT_EQ(memory_.FindActedOn("pillow_x"), nullptr);
}

// Renaming follows every category change, also a view's relabel through an Update op.
TEST(Memory, ACategoryChangeRenamesTheEntity) {
  Memory m;
  m.Reset({});
  Entity e;
  e.id = 4;
  e.name = "cup_4";
  e.category = "Cup";
  m.Restore({}, {{4, e}}, 5, 1);
  ASSERT_TRUE(m.SetDescription(4, {"Mug", EntityState::kNone, "", ""}));
  EXPECT_EQ(m.Find(4)->name, "mug_4");
  ASSERT_TRUE(m.SetDescription(4, {"Mug", EntityState::kHeld, "", ""}));
  EXPECT_EQ(m.Find(4)->name, "mug_4");
}

TEST_F(ProposerTest, RemovesWhatShouldBeVisibleButIsGone) {
  GeometricProposer p;
  scene_.Object("Mug", 80, 60, 1.5, 12);  // 25 px: big enough that missing it is evidence
  Step(p);
  int removed_at = -1;
  for (int k = 0; k < 6 && removed_at < 0; ++k) {
    scene_.Clear();  // background at 3 m where the mug was: it is not there
    if (Count(Step(p).ops, OpKind::kRemove) == 1) removed_at = k + 1;
  }
  EXPECT_EQ(removed_at, 4);  // remove_after_misses
  EXPECT_TRUE(memory_.entities().empty());
}

// The frames of a pick show the spot empty before the pick's result arrives (the object is in
// the hand, which the camera does not see). While the action is under way that is no evidence
// the object is gone; once its result is in, a spot still empty is.
TEST_F(ProposerTest, AnObjectBeingPickedIsNotRemovedBeforeThePicksResult) {
  GeometricProposer p;
  scene_.Object("Mug", 80, 60, 1.5, 12);
  Step(p);
  ASSERT_EQ(memory_.entities().size(), 1u);
  p.ActingOn(memory_, memory_.entities().begin()->second.name);
  for (int k = 0; k < 6; ++k) {
    scene_.Clear();
    EXPECT_EQ(Count(Step(p).ops, OpKind::kRemove), 0) << "frame " << k << " of the pick";
  }
  ASSERT_EQ(memory_.entities().size(), 1u);
  p.ActionDone();  // the pick failed, say, and the mug is not there
  int removed_at = -1;
  for (int k = 0; k < 6 && removed_at < 0; ++k) {
    scene_.Clear();
    if (Count(Step(p).ops, OpKind::kRemove) == 1) removed_at = k + 1;
  }
  EXPECT_EQ(removed_at, 4);
}

TEST_F(ProposerTest, AnOccludedOrOutOfViewObjectIsKept) {
  GeometricProposer p;
  scene_.Object("Mug", 80, 60, 1.5, 12);
  Step(p);
  for (int k = 0; k < 8; ++k) {
    scene_.Clear();
    scene_.Occluder(80, 60, 0.8, 20);  // something nearer covers it
    EXPECT_EQ(Count(Step(p).ops, OpKind::kRemove), 0);
  }
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();  // looking backwards
  for (int k = 0; k < 8; ++k) {
    scene_.Clear();
    scene_.view.world_T_camera = away;
    EXPECT_EQ(Count(Step(p).ops, OpKind::kRemove), 0);
  }
  EXPECT_EQ(memory_.entities().size(), 1u);
}

TEST_F(ProposerTest, APhantomNeedsASecondSightingWhenAskedTo) {
  ProposerOptions o;
  o.min_sightings = 2;
  GeometricProposer p(o);
  scene_.Object("Apple", 40, 30, 1.2);
  EXPECT_TRUE(Step(p).ops.empty());
  scene_.Clear();
  EXPECT_TRUE(Step(p).ops.empty());
  scene_.Clear();
  scene_.Object("Apple", 40, 30, 1.2);
  scene_.Object("Apple", 41, 30, 1.2);  // (a second box on it does no harm)
  EXPECT_EQ(Count(Step(p).ops, OpKind::kAdd), 1);
}

TEST_F(ProposerTest, RelationsFromGeometryAndHeldObjectsFollowTheGripper) {
  // A table whose top (z = 1.6 in this frame: the camera looks along +z) is just under the mug.
  memory_.Reset({{"table_1", "DiningTable", "kitchen_1",
                  Eigen::AlignedBox3d(Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 1.45)), false, false}});
  GeometricProposer p;
  scene_.Object("Mug", 80, 60, 1.5);
  Step(p);
  const Entity* mug = nullptr;
  for (const auto& [id, e] : memory_.entities()) {
    if (!e.is_static) mug = &e;
  }
  ASSERT_TRUE(mug);
  EXPECT_EQ(mug->relation, "on");
  EXPECT_EQ(mug->target, "table_1");
  const std::string name = mug->name;
  const auto picked = p.ApplyAction(&memory_, "pick", {name});
  ASSERT_EQ(picked.size(), 1u);
  EXPECT_EQ(memory_.FindByName(name)->state, EntityState::kHeld);
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(4, 5, 0);
  p.OnRobotPose(&memory_, base);
  EXPECT_NEAR(memory_.FindByName(name)->centroid.x(), 4.3, 1e-9);
  // Held objects are not removed for being absent from view; small far ones are no evidence.
  for (int k = 0; k < 6; ++k) {
    scene_.Clear();
    EXPECT_EQ(Count(Step(p).ops, OpKind::kRemove), 0);
  }
  const auto placed = p.ApplyAction(&memory_, "place", {name, "on", "table_1"});
  ASSERT_EQ(placed.size(), 1u);
  const Entity* after = memory_.FindByName(name);
  EXPECT_EQ(after->state, EntityState::kNone);
  EXPECT_EQ(after->target, "table_1");
  EXPECT_NEAR(after->centroid.z(), 1.5, 1e-9);
}

}  // namespace
}  // namespace mnemo::memory
