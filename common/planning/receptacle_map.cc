#include "planning/receptacle_map.h"

#include <cmath>
#include <limits>

namespace mnemo::planning {
namespace {
double PointBoxDistance(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& b) {
  return (b.min() - p).cwiseMax(p - b.max()).cwiseMax(0.0).norm();
}
}  // namespace

ReceptacleMap::ReceptacleMap(const geometry::OccupancyGrid& grid, std::vector<ReceptacleInfo> receptacles,
                             const Eigen::Vector2d& start, double robot_radius, double approach_m)
    : receptacles_(std::move(receptacles)), nav_(grid.Inflated(robot_radius)) {
  const size_t n = receptacles_.size();
  access_.assign(n, Eigen::Vector2d::Zero());
  reachable_.assign(n, false);
  const geometry::DistanceField from_start(nav_, start);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::AlignedBox2d fp(receptacles_[i].box.min().head<2>(), receptacles_[i].box.max().head<2>());
    const auto lo = nav_.CellOf(fp.min() - Eigen::Vector2d::Constant(approach_m));
    const auto hi = nav_.CellOf(fp.max() + Eigen::Vector2d::Constant(approach_m));
    double best = std::numeric_limits<double>::infinity();
    for (int r = lo.x(); r <= hi.x(); ++r) {
      for (int c = lo.y(); c <= hi.y(); ++c) {
        if (!std::isfinite(from_start.At(r, c))) continue;
        const Eigen::Vector2d p = nav_.CenterOf(r, c);
        const double d = PointBoxDistance(p, fp);
        if (d <= approach_m && d < best) {
          best = d;
          access_[i] = p;
          reachable_[i] = true;
        }
      }
    }
  }
  between_.assign(n * n, std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < n; ++i) {
    if (!reachable_[i]) continue;
    const geometry::DistanceField f(nav_, access_[i]);
    for (size_t j = 0; j < n; ++j) {
      if (reachable_[j]) between_[i * n + j] = i == j ? 0.0 : f.At(access_[j]);
    }
  }
}

int ReceptacleMap::Find(const std::string& id) const {
  for (size_t i = 0; i < receptacles_.size(); ++i) {
    if (receptacles_[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

std::vector<double> ReceptacleMap::FromPoint(const Eigen::Vector2d& p) const {
  const geometry::DistanceField f(nav_, p);
  std::vector<double> out(receptacles_.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < receptacles_.size(); ++i) {
    if (reachable_[i]) out[i] = f.At(access_[i]);
  }
  return out;
}

}  // namespace mnemo::planning
