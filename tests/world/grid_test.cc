#include "geometry/grid.h"

#include <cmath>

#include <gtest/gtest.h>

namespace mnemo::geometry {
namespace {

// 4 m x 2 m room, 5 cm cells, a wall at x = 2 m with a gap at the top (y in [1.6, 2]).
OccupancyGrid RoomWithWall() {
  OccupancyGrid g(Eigen::Vector2d(0, 0), 0.05, 80, 40);
  g.FillBox(Eigen::AlignedBox2d(Eigen::Vector2d(1.95, 0.0), Eigen::Vector2d(2.05, 1.6)), true);
  return g;
}

TEST(DistanceField, StraightLineInFreeSpaceIsEuclidean) {
  OccupancyGrid g(Eigen::Vector2d(0, 0), 0.05, 80, 40);
  DistanceField f(g, Eigen::Vector2d(0.225, 0.225));
  EXPECT_NEAR(f.At(Eigen::Vector2d(1.225, 0.225)), 1.0, 1e-4);
  // 8-connected: a 45-degree diagonal is exact.
  EXPECT_NEAR(f.At(Eigen::Vector2d(1.225, 1.225)), std::sqrt(2.0), 1e-4);
}

TEST(DistanceField, PathsGoAroundWallsAndBlockedCellsAreUnreachable) {
  const OccupancyGrid g = RoomWithWall();
  DistanceField f(g, Eigen::Vector2d(1.0, 0.5));
  const float through_gap = f.At(Eigen::Vector2d(3.0, 0.5));
  // Straight-line is 2 m; around the wall's end at y = 1.6 m it is at least 2 * hypot(1, 1.1).
  EXPECT_GT(through_gap, 2.0 * std::hypot(0.95, 1.1) - 0.05);
  EXPECT_LT(through_gap, 3.4);
  EXPECT_TRUE(std::isinf(f.At(Eigen::Vector2d(2.0, 0.5))));  // inside the wall
  const auto c = g.CellOf(Eigen::Vector2d(3.0, 0.5));
  const auto path = f.PathTo(c.x(), c.y());
  ASSERT_FALSE(path.empty());
  for (const auto& p : path) EXPECT_FALSE(g.OccupiedAt(p));
  bool used_gap = false;
  for (const auto& p : path) used_gap = used_gap || (std::abs(p.x() - 2.0) < 0.06 && p.y() > 1.6);
  EXPECT_TRUE(used_gap);
}

// A believed pose a few centimetres inside an obstacle (localisation error) steps out to the
// nearest free cell; one deep inside a thick obstacle reaches nothing.
TEST(DistanceField, StartJustInsideAnObstacleSnapsOutDeepInsideReachesNothing) {
  const OccupancyGrid g = RoomWithWall();
  DistanceField near(g, Eigen::Vector2d(1.97, 0.5));
  EXPECT_TRUE(near.start_valid());
  EXPECT_TRUE(near.snapped());
  EXPECT_NEAR(near.At(Eigen::Vector2d(1.0, 0.5)), 0.95, 0.06);
  OccupancyGrid thick(Eigen::Vector2d(0, 0), 0.05, 80, 40);
  thick.FillBox(Eigen::AlignedBox2d(Eigen::Vector2d(1.0, 0.0), Eigen::Vector2d(3.0, 2.0)), true);
  DistanceField deep(thick, Eigen::Vector2d(2.0, 1.0));
  EXPECT_FALSE(deep.start_valid());
  EXPECT_TRUE(std::isinf(deep.At(Eigen::Vector2d(0.5, 0.5))));
  DistanceField free_start(g, Eigen::Vector2d(1.0, 0.5));
  EXPECT_FALSE(free_start.snapped());
}

TEST(OccupancyGrid, InflationGrowsObstaclesByTheRadius) {
  const OccupancyGrid g = RoomWithWall().Inflated(0.25);
  EXPECT_TRUE(g.OccupiedAt(Eigen::Vector2d(1.8, 0.5)));   // 0.15 m from the wall face
  EXPECT_FALSE(g.OccupiedAt(Eigen::Vector2d(1.6, 0.5)));  // 0.35 m away
}

}  // namespace
}  // namespace mnemo::geometry
