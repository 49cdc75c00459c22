#include "world/world.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mnemo::world {
namespace {

// A home whose fridge holds something, and the first such object.
struct Fixture {
  Home home;
  int fridge = -1;
  int inside = -1;  // object in the fridge
  int surface_object = -1;
};

Fixture FindHome() {
  for (uint64_t seed = 0; seed < 200; ++seed) {
    Fixture f;
    f.home = GenerateHome(seed);
    for (size_t o = 0; o < f.home.objects.size(); ++o) {
      if (f.home.initial[o].relation == Relation::kIn && f.inside < 0) {
        f.inside = static_cast<int>(o);
        f.fridge = f.home.initial[o].furniture;
      }
      if (f.home.initial[o].relation == Relation::kOn && f.surface_object < 0) f.surface_object = static_cast<int>(o);
    }
    if (f.inside >= 0 && f.surface_object >= 0) return f;
  }
  ADD_FAILURE() << "no home with a filled fridge in 200 seeds";
  return {};
}

class WorldTest : public ::testing::Test {
 protected:
  void SetUp() override { fx_ = FindHome(); }
  const std::string& Id(int o) const { return fx_.home.objects[o].id; }
  const std::string& FId(int f) const { return fx_.home.furniture[f].id; }
  // A surface receptacle other than `not_this` that fits object `o`.
  int OtherSurface(int not_this) const {
    for (size_t f = 0; f < fx_.home.furniture.size(); ++f) {
      const auto& fu = fx_.home.furniture[f];
      if (static_cast<int>(f) != not_this && fu.kind == ReceptacleKind::kSurface && fu.box.sizes().x() > 0.5 &&
          fu.box.sizes().y() > 0.5) {
        return static_cast<int>(f);
      }
    }
    return -1;
  }
  // Perfect localisation: for tests that check where the robot truly ends up.
  static WorldOptions Exact() {
    WorldOptions o;
    o.localisation.enabled = false;
    return o;
  }
  Fixture fx_;
};

TEST_F(WorldTest, NavigateReachesTheReceptacleAndCountsDistance) {
  World w(fx_.home, Exact());
  const int f = fx_.home.initial[fx_.surface_object].furniture;
  const auto out = w.Execute({Skill::kNavigate, {FId(f)}});
  ASSERT_TRUE(out.success) << out.reason;
  EXPECT_LE(w.DistanceToFurniture(f), w.options().approach_m + 0.05);
  EXPECT_GE(out.travel_m, (w.state().robot.xy - fx_.home.start).norm() - 1e-6);  // no shorter than straight
  EXPECT_DOUBLE_EQ(w.state().odometry_m, out.travel_m);
  EXPECT_FALSE(out.views.empty());
  EXPECT_EQ(w.state().steps, 1u);
}

// A second look from another side: navigating to a receptacle with a point of it stands by that
// point, still next to the receptacle and facing it.
TEST_F(WorldTest, NavigateToAPointOfAReceptacleStandsOnThatSide) {
  World w(fx_.home, Exact());
  const int f = OtherSurface(-1);
  ASSERT_GE(f, 0);
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {FId(f)}}).success);
  const Eigen::Vector2d first = w.state().robot.xy;
  const auto& box = fx_.home.furniture[f].box;
  const Eigen::Vector2d lo = box.min().head<2>(), hi = box.max().head<2>(), c = (lo + hi) / 2;
  // The footprint's corner farthest from where the robot stood.
  Eigen::Vector2d far(first.x() < c.x() ? hi.x() : lo.x(), first.y() < c.y() ? hi.y() : lo.y());
  SkillCall call{Skill::kNavigate, {FId(f)}, Eigen::Vector3d(far.x(), far.y(), box.max().z())};
  const auto out = w.Execute(call);
  ASSERT_TRUE(out.success) << out.reason;
  const Eigen::Vector2d second = w.state().robot.xy;
  EXPECT_LT((second - far).norm(), (first - far).norm()) << "not on the point's side";
  EXPECT_LE((second - far).norm(), w.options().approach_m + 0.1);
  EXPECT_LE(w.DistanceToFurniture(f), w.options().approach_m + 0.05);
  const Eigen::Vector2d to = c - second;
  EXPECT_NEAR(std::remainder(w.state().robot.yaw - std::atan2(to.y(), to.x()), 2 * M_PI), 0.0, 1e-6) << "not facing it";
}

TEST_F(WorldTest, UnknownEntityFailsWithReasonAndLeavesTheRobot) {
  World w(fx_.home);
  const auto before = w.state().robot.xy;
  const auto out = w.Execute({Skill::kNavigate, {"unicorn_9"}});
  EXPECT_FALSE(out.success);
  EXPECT_NE(out.reason.find("unicorn_9"), std::string::npos);
  EXPECT_EQ(w.state().robot.xy, before);
  EXPECT_EQ(w.state().steps, 1u);  // a failed call still costs a step
  EXPECT_FALSE(w.Execute({Skill::kNavigate, {}}).success);
  EXPECT_FALSE(w.Execute({Skill::kWait, {"x"}}).success);
  EXPECT_FALSE(w.Execute({Skill::kPlace, {Id(fx_.surface_object), "on"}}).success);
}

TEST_F(WorldTest, PickAndPlaceWithTheirPreconditions) {
  World w(fx_.home);
  const int o = fx_.surface_object;
  const int from = fx_.home.initial[o].furniture;
  const int to = OtherSurface(from);
  ASSERT_GE(to, 0);
  // Too far from the start (usually): navigate first, then pick.
  if ((w.state().robot.xy - fx_.home.initial[o].position.head<2>()).norm() > 1.4) {
    const auto far = w.Execute({Skill::kPick, {Id(o)}});
    EXPECT_FALSE(far.success);
    EXPECT_NE(far.reason.find("out of reach"), std::string::npos);
  }
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {Id(o)}}).success);
  const auto pick = w.Execute({Skill::kPick, {Id(o)}});
  ASSERT_TRUE(pick.success) << pick.reason;
  EXPECT_EQ(w.state().held, o);
  EXPECT_FALSE(w.ObjectExposed(o));
  EXPECT_NE(w.Execute({Skill::kPick, {Id(fx_.inside)}}).reason.find("already holds"), std::string::npos);
  // Wrong relation for a surface.
  EXPECT_NE(w.Execute({Skill::kPlace, {Id(o), "within", FId(to)}}).reason.find("not within"), std::string::npos);
  EXPECT_FALSE(w.Execute({Skill::kPlace, {Id(o), "under", FId(to)}}).success);
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {FId(to)}}).success);
  const auto place = w.Execute({Skill::kPlace, {Id(o), "on", FId(to)}});
  ASSERT_TRUE(place.success) << place.reason;
  EXPECT_EQ(w.state().held, -1);
  EXPECT_EQ(w.state().placements[o].furniture, to);
  EXPECT_EQ(w.state().placements[o].relation, Relation::kOn);
  EXPECT_NEAR(w.state().placements[o].position.z() - fx_.home.objects[o].size.z() / 2, fx_.home.furniture[to].box.max().z(), 1e-9);
  EXPECT_NE(w.Execute({Skill::kPlace, {Id(o), "on", FId(to)}}).reason.find("not in the hand"), std::string::npos);
}

TEST_F(WorldTest, ClosedContainersHideTheirContentsUntilOpened) {
  World w(fx_.home);
  const int o = fx_.inside, f = fx_.fridge;
  EXPECT_FALSE(w.ObjectExposed(o));
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {FId(f)}}).success);
  EXPECT_NE(w.Execute({Skill::kPick, {Id(o)}}).reason.find("inside closed"), std::string::npos);
  ASSERT_TRUE(w.Execute({Skill::kOpen, {FId(f)}}).success);
  EXPECT_NE(w.Execute({Skill::kOpen, {FId(f)}}).reason.find("already open"), std::string::npos);
  EXPECT_TRUE(w.ObjectExposed(o));
  ASSERT_TRUE(w.Execute({Skill::kPick, {Id(o)}}).success);
  ASSERT_TRUE(w.Execute({Skill::kClose, {FId(f)}}).success);
  EXPECT_NE(w.Execute({Skill::kPlace, {Id(o), "within", FId(f)}}).reason.find("closed"), std::string::npos);
  ASSERT_TRUE(w.Execute({Skill::kOpen, {FId(f)}}).success);
  const auto back = w.Execute({Skill::kPlace, {Id(o), "within", FId(f)}});
  ASSERT_TRUE(back.success) << back.reason;
  EXPECT_EQ(w.state().placements[o].relation, Relation::kIn);
  // Something not openable.
  const int surface = OtherSurface(f);
  EXPECT_NE(w.Execute({Skill::kOpen, {FId(surface)}}).reason.find("cannot be opened"), std::string::npos);
}

TEST_F(WorldTest, OpeningNeedsReach) {
  World w(fx_.home);
  if (w.DistanceToFurniture(fx_.fridge) <= w.options().reach_m) GTEST_SKIP() << "fridge starts within reach";
  EXPECT_NE(w.Execute({Skill::kOpen, {FId(fx_.fridge)}}).reason.find("out of reach"), std::string::npos);
}

TEST_F(WorldTest, ObjectsAreResolvedByWhereTheMemoryBelievesThemToBe) {
  World w(fx_.home, Exact());
  const int o = fx_.surface_object;
  const Eigen::Vector3d where = fx_.home.initial[o].position + Eigen::Vector3d(0.1, -0.05, 0.02);
  const std::string memory_name = SnakeCase(fx_.home.objects[o].type) + "_77";  // not a world id
  SkillCall nav{Skill::kNavigate, {memory_name}, where};
  ASSERT_TRUE(w.Execute(nav).success);
  SkillCall pick{Skill::kPick, {memory_name}, where};
  const auto out = w.Execute(pick);
  ASSERT_TRUE(out.success) << out.reason;
  EXPECT_EQ(w.state().held, o);
  // Nothing there: a clear failure.
  SkillCall nowhere{Skill::kPick, {memory_name}, Eigen::Vector3d(-50, -50, 0)};
  const auto none = w.Execute(nowhere);
  EXPECT_FALSE(none.success);
  EXPECT_EQ(none.cause, FailureCause::kNotFound);
  EXPECT_EQ(none.seen_object, -1);
}

// Pick takes only what was asked for: another category at the very spot is not a mug.
TEST_F(WorldTest, PickRefusesAnotherCategoryAndItsReasonNamesNoTrueId) {
  World w(fx_.home, Exact());
  const int o = fx_.surface_object;
  const Eigen::Vector3d where = fx_.home.initial[o].position;
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {Id(o)}}).success);
  const std::string other = SnakeCase(fx_.home.objects[o].type) == "apple" ? "pillow_3" : "apple_3";
  const auto out = w.Execute({Skill::kPick, {other}, where});
  ASSERT_FALSE(out.success);
  EXPECT_EQ(out.cause, FailureCause::kNotFound);
  // Its reason names only what the robot was told: no true id, no true distance (what the robot's
  // close look sees is the camera's to add, world::CloseLook).
  EXPECT_EQ(out.reason.find(Id(o)), std::string::npos) << out.reason;
  EXPECT_EQ(out.reason.find(" at "), std::string::npos) << out.reason;
  EXPECT_NE(out.reason.find("no " + other + " within 50 cm"), std::string::npos) << out.reason;
  EXPECT_EQ(w.state().held, -1);
}

// The close look at the spot: what the camera sees right there is reported, as a detector would
// label it; nothing when the camera does not see it, or when it is only a neighbour.
TEST_F(WorldTest, AFailedPickSaysWhatTheCameraSeesAtTheSpot) {
  World w(fx_.home, Exact());
  const int o = fx_.surface_object;
  const Eigen::Vector3d where = fx_.home.initial[o].position;
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {Id(o)}}).success);
  const std::string other = SnakeCase(fx_.home.objects[o].type) == "apple" ? "pillow_3" : "apple_3";
  w.SetInView(std::vector<int>{o});
  const auto seen = w.Execute({Skill::kPick, {other}, where});
  ASSERT_FALSE(seen.success);
  EXPECT_EQ(seen.seen_object, o);
  EXPECT_EQ(seen.seen_instead, fx_.home.objects[o].type);
  // A neighbour 30 cm away is not what the entity was.
  const auto neighbour = w.Execute({Skill::kPick, {other}, Eigen::Vector3d(where + Eigen::Vector3d(0.3, 0, 0))});
  ASSERT_FALSE(neighbour.success);
  EXPECT_EQ(neighbour.seen_instead, "");
  EXPECT_EQ(neighbour.seen_object, -1);
  // Not in view: the camera cannot say.
  w.SetInView(std::vector<int>{});
  const auto unseen = w.Execute({Skill::kPick, {other}, where});
  ASSERT_FALSE(unseen.success);
  EXPECT_EQ(unseen.seen_instead, "");
  // The right category is picked, and a success carries no look.
  w.SetInView(std::vector<int>{o});
  const auto ok = w.Execute({Skill::kPick, {SnakeCase(fx_.home.objects[o].type) + "_3"}, where});
  ASSERT_TRUE(ok.success) << ok.reason;
  EXPECT_EQ(ok.seen_instead, "");
}

// Navigating to an object stops on its side of the walls: from the next room, a wall away, the
// robot could neither see nor reach it. Checked for every object of three homes, against the
// walls' footprints sampled every 2 cm along the line of sight.
TEST(WorldNavigation, ARobotSentToAnObjectStopsWithNoWallBetweenThem) {
  int checked = 0;
  for (uint64_t seed = 100; seed < 103; ++seed) {
    const Home home = GenerateHome(seed);
    WorldOptions o;
    o.localisation.enabled = false;
    for (size_t ob = 0; ob < home.objects.size(); ++ob) {
      World w(home, o);
      if (!w.ObjectExposed(static_cast<int>(ob))) continue;
      const auto out = w.Execute({Skill::kNavigate, {home.objects[ob].id}});
      if (!out.success) continue;
      const Eigen::Vector2d a = w.state().robot.xy, b = w.ObjectPosition(static_cast<int>(ob)).head<2>();
      const int n = static_cast<int>((b - a).norm() / 0.02) + 1;
      bool wall = false;
      for (const auto& wl : home.walls) {
        const Eigen::AlignedBox2d box(wl.box.min().head<2>(), wl.box.max().head<2>());
        for (int k = 0; k <= n && !wall; ++k) wall = box.contains(a + (b - a) * (static_cast<double>(k) / n));
      }
      EXPECT_FALSE(wall) << "home " << seed << ": a wall between the robot and " << home.objects[ob].id;
      ++checked;
    }
  }
  EXPECT_GT(checked, 60);
}

// The route a navigation reports is the floor the base drove: it starts where the robot stood,
// ends where it stands, steps a grid cell or so at a time, and passes through doors, never
// through a wall (the run report draws it; a line from pose to pose cut through walls).
TEST(WorldNavigation, TheRouteDrivenRunsFromStartToStopThroughNoWall) {
  int crossed_rooms = 0;
  for (uint64_t seed = 100; seed < 103; ++seed) {
    const Home home = GenerateHome(seed);
    WorldOptions o;
    o.localisation.enabled = false;
    World w(home, o);
    for (const auto& f : home.furniture) {
      const Eigen::Vector2d from = w.state().robot.xy;
      const int room_before = home.RoomAt(from);
      const auto out = w.Execute({Skill::kNavigate, {f.id}});
      if (!out.success || out.travel_m < 0.2) continue;
      ASSERT_GE(out.route.size(), 2u) << f.id;
      EXPECT_LT((out.route.front() - from).norm(), 0.1) << "home " << seed << " to " << f.id;
      EXPECT_LT((out.route.back() - w.state().robot.xy).norm(), 1e-9) << "home " << seed << " to " << f.id;
      for (size_t k = 1; k < out.route.size(); ++k) {
        EXPECT_LT((out.route[k] - out.route[k - 1]).norm(), 0.2) << "home " << seed << " to " << f.id << " jumps at " << k;
      }
      for (const auto& p : out.route) {
        for (const auto& wl : home.walls) {
          const Eigen::AlignedBox2d box(wl.box.min().head<2>(), wl.box.max().head<2>());
          EXPECT_FALSE(box.contains(p)) << "home " << seed << ": the route to " << f.id << " runs through a wall at "
                                        << p.transpose();
        }
      }
      crossed_rooms += home.RoomAt(w.state().robot.xy) != room_before;
    }
  }
  EXPECT_GT(crossed_rooms, 5) << "too few routes through a door to tell";
}

// A pick needs its object seen from where the base stands; the renderer says what that is.
TEST_F(WorldTest, PickNeedsTheObjectInView) {
  World w(fx_.home, Exact());
  const int o = fx_.surface_object;
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {Id(o)}}).success);
  const std::string name = SnakeCase(fx_.home.objects[o].type) + "_5";
  w.SetInView(std::vector<int>{});
  const auto unseen = w.Execute({Skill::kPick, {name}, fx_.home.initial[o].position});
  EXPECT_FALSE(unseen.success);
  EXPECT_NE(unseen.reason.find("not in view"), std::string::npos) << unseen.reason;
  w.SetInView(std::vector<int>{o});
  EXPECT_TRUE(w.Execute({Skill::kPick, {name}, fx_.home.initial[o].position}).success);
}

// The localisation error is stationary with the configured spread and correlated over seconds:
// neighbouring views share most of it, so it does not average away.
TEST_F(WorldTest, LocalisationErrorIsCorrelatedAndHasTheConfiguredSpread) {
  WorldOptions opts;
  opts.seed = 9;
  World w(fx_.home, opts);
  const auto& lo = opts.localisation;
  const int n = 20000;
  double sx = 0, sxx = 0, sxy = 0, syaw = 0;
  double prev = w.state().loc_error.x();
  for (int k = 0; k < n; ++k) {
    w.AdvanceLocalisation(lo.seconds_per_view);
    const double x = w.state().loc_error.x();
    sx += x;
    sxx += x * x;
    sxy += x * prev;
    syaw += std::pow(w.state().loc_error.z(), 2);
    prev = x;
  }
  const double var = sxx / n - std::pow(sx / n, 2);
  EXPECT_NEAR(std::sqrt(var), lo.sigma_xy_m, 0.15 * lo.sigma_xy_m);
  EXPECT_NEAR(std::sqrt(syaw / n), lo.sigma_yaw_rad, 0.15 * lo.sigma_yaw_rad);
  EXPECT_NEAR(sxy / n / var, std::exp(-lo.seconds_per_view / lo.correlation_s), 0.03);
  // The estimate is the truth plus that error, in the base pose and the camera pose alike.
  const Eigen::Vector3d e = w.state().loc_error;
  EXPECT_NEAR((w.EstimatedBasePose().translation().head<2>() - w.BasePose().translation().head<2>() - e.head<2>()).norm(), 0, 1e-12);
  EXPECT_NEAR((w.EstimatedCameraPose(w.state().robot).translation() - w.CameraPose().translation()).head<2>().norm(),
              e.head<2>().norm(), 1e-9);
}

// A goal given in the believed frame lands where the error puts it.
TEST_F(WorldTest, NavigationGoalsLandWhereTheLocalisationErrorPutsThem) {
  const int f = fx_.home.initial[fx_.surface_object].furniture;
  World exact(fx_.home, Exact());
  ASSERT_TRUE(exact.Execute({Skill::kNavigate, {FId(f)}}).success);
  World off(fx_.home, Exact());
  WorldState s = off.Snapshot();
  s.loc_error = Eigen::Vector3d(0.3, -0.2, 0.0);
  ASSERT_TRUE(off.Restore(s));
  ASSERT_TRUE(off.Execute({Skill::kNavigate, {FId(f)}}).success);
  // The robot believes it stands where the exact one does; it truly stands shifted by -error
  // (to the grid's resolution and the approach band).
  const Eigen::Vector2d believed = off.EstimatedBasePose().translation().head<2>();
  EXPECT_LT((off.state().robot.xy - (exact.state().robot.xy - Eigen::Vector2d(0.3, -0.2))).norm(), 0.3);
  EXPECT_GT((off.state().robot.xy - exact.state().robot.xy).norm(), 0.15);
  EXPECT_LT((believed - exact.state().robot.xy).norm(), 0.3);
}

TEST_F(WorldTest, ExploreLooksAroundInsideTheRoom) {
  World w(fx_.home);
  const auto& room = fx_.home.rooms.back();
  const auto out = w.Execute({Skill::kExplore, {room.id}});
  ASSERT_TRUE(out.success) << out.reason;
  EXPECT_TRUE(room.box.contains(w.state().robot.xy));
  ASSERT_GE(out.views.size(), 8u);
  EXPECT_FALSE(w.Execute({Skill::kExplore, {"attic_1"}}).success);
}

TEST_F(WorldTest, DoneEndsTheEpisode) {
  World w(fx_.home);
  ASSERT_TRUE(w.Execute({Skill::kDone, {}}).success);
  EXPECT_TRUE(w.state().done);
  EXPECT_NE(w.Execute({Skill::kWait, {}}).reason.find("done"), std::string::npos);
}

TEST_F(WorldTest, SnapshotRestoreBranchesARolloutExactly) {
  WorldOptions opts;
  opts.person_rate = 0.5;
  opts.seed = 3;
  World w(fx_.home, opts);
  ASSERT_TRUE(w.Execute({Skill::kNavigate, {Id(fx_.surface_object)}}).success);
  const WorldState snap = w.Snapshot();
  std::vector<SkillCall> branch = {{Skill::kPick, {Id(fx_.surface_object)}}, {Skill::kWait, {}},
                                   {Skill::kExplore, {fx_.home.rooms[0].id}}, {Skill::kWait, {}}};
  for (const auto& c : branch) w.Execute(c);
  const WorldState after_first = w.Snapshot();
  ASSERT_TRUE(w.Restore(snap));
  EXPECT_EQ(w.state().robot.xy, snap.robot.xy);
  EXPECT_EQ(w.state().held, -1);
  for (const auto& c : branch) w.Execute(c);
  // Same calls from the same snapshot: the same outcome, person included.
  EXPECT_EQ(w.state().robot.xy, after_first.robot.xy);
  EXPECT_EQ(w.state().held, after_first.held);
  EXPECT_EQ(w.state().steps, after_first.steps);
  for (size_t o = 0; o < fx_.home.objects.size(); ++o) {
    EXPECT_EQ(w.state().placements[o].position, after_first.placements[o].position);
  }
}

TEST_F(WorldTest, RestoreRejectsASnapshotThatDoesNotFit) {
  World w(fx_.home);
  WorldState bad = w.Snapshot();
  bad.placements.pop_back();
  EXPECT_FALSE(w.Restore(bad));
  WorldState nan = w.Snapshot();
  nan.robot.xy.x() = std::nan("");
  EXPECT_FALSE(w.Restore(nan));
  EXPECT_EQ(w.state().placements.size(), fx_.home.objects.size());
  EXPECT_TRUE(std::isfinite(w.state().robot.xy.x()));
}

TEST_F(WorldTest, ThePersonMovesObjectsBetweenReceptacles) {
  WorldOptions opts;
  opts.person_rate = 1.0;
  opts.seed = 11;
  World w(fx_.home, opts);
  int moved = 0;
  for (int k = 0; k < 10; ++k) {
    const auto out = w.Execute({Skill::kWait, {}});
    for (const auto& id : out.moved_by_person) {
      const int o = fx_.home.FindObject(id);
      ASSERT_GE(o, 0);
      EXPECT_EQ(w.state().placements[o].relation, Relation::kOn);
      ++moved;
    }
  }
  EXPECT_GE(moved, 8);
  World still(fx_.home);
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(still.Execute({Skill::kWait, {}}).moved_by_person.empty());
}

}  // namespace
}  // namespace mnemo::world
