#include "planning/receptacle_map.h"

#include <cmath>
#include <limits>

namespace mnemo::planning {
namespace {
double PointBoxDistance(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& b) {
  return (b.min() - p).cwiseMax(p - b.max()).cwiseMax(0.0).norm();
}
Eigen::AlignedBox2d Footprint(const ReceptacleInfo& r) { return {r.box.min().head<2>(), r.box.max().head<2>()}; }
}  // namespace

ReceptacleMap::ReceptacleMap(const geometry::OccupancyGrid& grid, std::vector<ReceptacleInfo> receptacles,
                             const Eigen::Vector2d& start, double robot_radius, double approach_m)
    : receptacles_(std::move(receptacles)), nav_(grid.Inflated(robot_radius)), raw_(grid), approach_m_(approach_m) {
  const size_t n = receptacles_.size();
  access_.assign(n, Eigen::Vector2d::Zero());
  reachable_.assign(n, false);
  const geometry::DistanceField from_start(nav_, start);
  reach_cells_.assign(static_cast<size_t>(nav_.width()) * nav_.height(), 0);
  for (int r = 0; r < nav_.height(); ++r) {
    for (int c = 0; c < nav_.width(); ++c) reach_cells_[nav_.Index(r, c)] = std::isfinite(from_start.At(r, c)) ? 1 : 0;
  }
  for (size_t i = 0; i < n; ++i) {
    const Eigen::AlignedBox2d fp = Footprint(receptacles_[i]);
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
  for (size_t i = 0; i < n; ++i) {
    if (!reachable_[i]) continue;
    const auto c = nav_.CellOf(access_[i]);
    access_cells_.push_back(nav_.Index(c.x(), c.y()));
  }
  between_.assign(n * n, std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < n; ++i) {
    if (!reachable_[i]) continue;
    const geometry::DistanceField f(nav_, access_[i], access_cells_);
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
  const geometry::DistanceField f(nav_, p, access_cells_);
  std::vector<double> out(receptacles_.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < receptacles_.size(); ++i) {
    if (reachable_[i]) out[i] = f.At(access_[i]);
  }
  return out;
}

Eigen::Vector2d ReceptacleMap::NearestOnFootprint(int i, const Eigen::Vector2d& p) const {
  const auto fp = Footprint(receptacles_[i]);
  return p.cwiseMax(fp.min()).cwiseMin(fp.max());
}

std::optional<Eigen::Vector2d> ReceptacleMap::OtherSide(int i, const Eigen::Vector2d& stood, double min_apart_m) const {
  if (i < 0 || i >= size() || !reachable_[i]) return std::nullopt;
  const Eigen::AlignedBox2d fp = Footprint(receptacles_[i]);
  const auto lo = nav_.CellOf(fp.min() - Eigen::Vector2d::Constant(approach_m_));
  const auto hi = nav_.CellOf(fp.max() + Eigen::Vector2d::Constant(approach_m_));
  // A wall or another piece of furniture between the cell and the footprint: sampled at a
  // quarter cell, short of the footprint's own rasterised edge.
  const double step = raw_.resolution() / 4, edge = 1.5 * raw_.resolution();
  auto clear = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
    const double len = (to - from).norm();
    for (double t = 0; t < len - edge; t += step) {
      if (raw_.OccupiedAt(from + (to - from) * (t / len))) return false;
    }
    return true;
  };
  std::optional<Eigen::Vector2d> best;
  double best_d = min_apart_m;
  for (int r = lo.x(); r <= hi.x(); ++r) {
    for (int c = lo.y(); c <= hi.y(); ++c) {
      if (!nav_.InBounds(r, c) || !reach_cells_[nav_.Index(r, c)]) continue;
      const Eigen::Vector2d p = nav_.CenterOf(r, c);
      const Eigen::Vector2d on = NearestOnFootprint(i, p);
      const double d = (p - stood).norm();
      if ((p - on).norm() > approach_m_ || d < best_d || !clear(p, on)) continue;
      best_d = d;
      best = p;
    }
  }
  return best;
}

}  // namespace mnemo::planning
