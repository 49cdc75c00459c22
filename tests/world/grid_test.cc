#include "geometry/grid.h"

#include <cmath>
#include <queue>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "world/world.h"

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

// Dijkstra as plainly as it can be written, bounds checked at every step: what DistanceField
// must equal, distance for distance and parent for parent (routes, travel and so outcomes
// follow from both).
std::pair<std::vector<float>, std::vector<int>> PlainDijkstra(const OccupancyGrid& g, int start) {
  std::vector<float> dist(g.cells().size(), DistanceField::kUnreachable);
  std::vector<int> parent(dist.size(), -1);
  std::priority_queue<std::pair<float, int>, std::vector<std::pair<float, int>>, std::greater<>> open;
  dist[start] = 0.0f;
  open.emplace(0.0f, start);
  const float res = static_cast<float>(g.resolution()), diag = res * 1.41421356f;
  const int di[8] = {-1, 1, 0, 0, -1, -1, 1, 1}, dj[8] = {0, 0, -1, 1, -1, 1, -1, 1};
  while (!open.empty()) {
    const auto [d, idx] = open.top();
    open.pop();
    if (d > dist[idx]) continue;
    const int i = idx / g.width(), j = idx % g.width();
    for (int k = 0; k < 8; ++k) {
      if (g.Occupied(i + di[k], j + dj[k])) continue;
      if (k >= 4 && (g.Occupied(i + di[k], j) || g.Occupied(i, j + dj[k]))) continue;
      const int n = g.Index(i + di[k], j + dj[k]);
      const float nd = d + (k < 4 ? res : diag);
      if (nd < dist[n]) {
        dist[n] = nd;
        parent[n] = idx;
        open.emplace(nd, n);
      }
    }
  }
  return {std::move(dist), std::move(parent)};
}

TEST(DistanceField, EqualsPlainDijkstraBitForBitOnGeneratedHomes) {
  int compared = 0;
  for (uint64_t seed : {3ull, 8ull}) {
    const world::World w(world::GenerateHome(seed));
    const OccupancyGrid& g = w.nav_grid();
    for (const auto& room : w.home().rooms) {
      const Eigen::Vector2d at = room.box.center().head<2>();
      const DistanceField field(g, at);
      const auto c = g.CellOf(at);
      if (!field.start_valid() || field.snapped() || g.Occupied(c.x(), c.y())) continue;
      const auto [dist, parent] = PlainDijkstra(g, g.Index(c.x(), c.y()));
      for (int i = 0; i < g.height(); ++i) {
        for (int j = 0; j < g.width(); ++j) {
          const int idx = g.Index(i, j);
          ASSERT_EQ(field.At(i, j), dist[idx]) << "seed " << seed << " cell " << i << "," << j;
          if (!std::isfinite(dist[idx]) || (i * 7 + j) % 97 != 0) continue;
          // The path must retrace the plain parents (sampled cells; a path is up to a few
          // hundred cells long).
          const auto path = field.PathTo(i, j);
          ASSERT_FALSE(path.empty());
          int at_cell = idx;
          for (auto it = path.rbegin(); it != path.rend(); ++it, at_cell = at_cell < 0 ? -1 : parent[at_cell]) {
            ASSERT_GE(at_cell, 0);
            const auto pc = g.CellOf(*it);
            ASSERT_EQ(g.Index(pc.x(), pc.y()), at_cell) << "seed " << seed << " path to " << i << "," << j;
          }
          ASSERT_EQ(at_cell, -1);
        }
      }
      ++compared;
    }
  }
  EXPECT_GE(compared, 3);
}

// A search stopped once some cells are settled gives those cells the full field's distances and
// paths, bit for bit: near cells, far ones, blocked ones and cells out of the grid among them.
TEST(DistanceField, AStoppedSearchGivesTheCellsItSettledTheirFullDistancesAndPaths) {
  const world::World w(world::GenerateHome(6));
  const OccupancyGrid& g = w.nav_grid();
  int checked = 0;
  for (const auto& room : w.home().rooms) {
    const Eigen::Vector2d from = room.box.center().head<2>();
    const DistanceField full(g, from);
    if (!full.start_valid()) continue;
    for (int pick = 1; pick <= 3; ++pick) {
      std::vector<int> settle = {-5, g.width() * g.height() + 3};
      for (int idx = pick * 7919 % 97; idx < g.width() * g.height(); idx += 97 * pick * pick) settle.push_back(idx);
      const DistanceField part(g, from, settle);
      for (int idx : settle) {
        if (idx < 0 || idx >= g.width() * g.height()) continue;
        const int i = idx / g.width(), j = idx % g.width();
        ASSERT_EQ(part.At(i, j), full.At(i, j)) << "cell " << i << "," << j;
        ASSERT_EQ(part.PathTo(i, j), full.PathTo(i, j)) << "cell " << i << "," << j;
        ++checked;
      }
    }
    // A handful of cells near the start: the search must stop long before the home is covered.
    const auto c = g.CellOf(from);
    std::vector<int> near;
    for (int di = -2; di <= 2; ++di) near.push_back(g.Index(c.x() + di, c.y()));
    const DistanceField close(g, from, near);
    for (int idx : near) ASSERT_EQ(close.At(idx / g.width(), idx % g.width()), full.At(idx / g.width(), idx % g.width()));
    int reached = 0;
    for (int idx = 0; idx < g.width() * g.height(); ++idx) reached += std::isfinite(close.At(idx / g.width(), idx % g.width()));
    EXPECT_LT(reached, g.width() * g.height() / 10) << "a search for cells next to the start covered the home";
  }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace mnemo::geometry
