#include "geometry/grid.h"

#include <cmath>
#include <queue>

namespace mnemo::geometry {

Eigen::Vector2i OccupancyGrid::CellOf(const Eigen::Vector2d& p) const {
  return {static_cast<int>(std::floor((p.y() - origin_.y()) / resolution_)),
          static_cast<int>(std::floor((p.x() - origin_.x()) / resolution_))};
}

Eigen::Vector2d OccupancyGrid::CenterOf(int i, int j) const {
  return origin_ + Eigen::Vector2d((j + 0.5) * resolution_, (i + 0.5) * resolution_);
}

bool OccupancyGrid::OccupiedAt(const Eigen::Vector2d& p) const {
  const auto c = CellOf(p);
  return Occupied(c.x(), c.y());
}

void OccupancyGrid::FillBox(const Eigen::AlignedBox2d& box, bool occupied) {
  const auto lo = CellOf(box.min());
  const auto hi = CellOf(box.max());
  for (int i = std::max(0, lo.x()); i <= std::min(height_ - 1, hi.x()); ++i) {
    for (int j = std::max(0, lo.y()); j <= std::min(width_ - 1, hi.y()); ++j) {
      if (box.contains(CenterOf(i, j))) cells_[Index(i, j)] = occupied ? 1 : 0;
    }
  }
}

OccupancyGrid OccupancyGrid::Inflated(double radius) const {
  OccupancyGrid out = *this;
  const int r = static_cast<int>(std::ceil(radius / resolution_));
  std::vector<std::pair<int, int>> disk;
  for (int di = -r; di <= r; ++di) {
    for (int dj = -r; dj <= r; ++dj) {
      if ((di * di + dj * dj) * resolution_ * resolution_ <= radius * radius) disk.emplace_back(di, dj);
    }
  }
  for (int i = 0; i < height_; ++i) {
    for (int j = 0; j < width_; ++j) {
      if (!cells_[Index(i, j)]) continue;
      for (const auto& [di, dj] : disk) out.Set(i + di, j + dj, true);
    }
  }
  return out;
}

DistanceField::DistanceField(const OccupancyGrid& grid, const Eigen::Vector2d& start)
    : grid_(&grid),
      dist_(static_cast<size_t>(grid.width()) * grid.height(), kUnreachable),
      parent_(dist_.size(), -1) {
  Eigen::Vector2i s = grid.CellOf(start);
  if (grid.Occupied(s.x(), s.y())) {
    // A believed pose a few centimetres inside an inflated obstacle (localisation error, a
    // robot that stopped close to a wall): start from the nearest free cell within kSnapCells,
    // as a local planner would step out. Farther than that the start is invalid.
    int best = -1;
    for (int r = 1; r <= kSnapCells && best < 0; ++r) {
      int best_d2 = r * r + 1;
      for (int di = -r; di <= r; ++di) {
        for (int dj = -r; dj <= r; ++dj) {
          const int d2 = di * di + dj * dj;
          if (d2 > r * r || d2 >= best_d2 || grid.Occupied(s.x() + di, s.y() + dj)) continue;
          best_d2 = d2;
          best = grid.Index(s.x() + di, s.y() + dj);
        }
      }
    }
    if (best < 0) return;
    s = Eigen::Vector2i(best / grid.width(), best % grid.width());
    snapped_ = true;
  }
  start_valid_ = true;
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  const int s_idx = grid.Index(s.x(), s.y());
  dist_[s_idx] = 0.0f;
  open.emplace(0.0f, s_idx);
  const float res = static_cast<float>(grid.resolution());
  const float diag = res * 1.41421356f;
  static const int kDi[8] = {-1, 1, 0, 0, -1, -1, 1, 1};
  static const int kDj[8] = {0, 0, -1, 1, -1, 1, -1, 1};
  const int w = grid.width();
  while (!open.empty()) {
    const auto [d, idx] = open.top();
    open.pop();
    if (d > dist_[idx]) continue;
    const int i = idx / w, j = idx % w;
    for (int k = 0; k < 8; ++k) {
      const int ni = i + kDi[k], nj = j + kDj[k];
      if (grid.Occupied(ni, nj)) continue;
      // No corner cutting: a diagonal step needs both orthogonal neighbours free.
      if (k >= 4 && (grid.Occupied(i + kDi[k], j) || grid.Occupied(i, j + kDj[k]))) continue;
      const int nidx = ni * w + nj;
      const float nd = d + (k < 4 ? res : diag);
      if (nd < dist_[nidx]) {
        dist_[nidx] = nd;
        parent_[nidx] = idx;
        open.emplace(nd, nidx);
      }
    }
  }
}

float DistanceField::At(const Eigen::Vector2d& p) const {
  const auto c = grid_->CellOf(p);
  return At(c.x(), c.y());
}

std::vector<Eigen::Vector2d> DistanceField::PathTo(int i, int j) const {
  std::vector<Eigen::Vector2d> path;
  if (!grid_->InBounds(i, j) || !std::isfinite(dist_[grid_->Index(i, j)])) return path;
  for (int idx = grid_->Index(i, j); idx >= 0; idx = parent_[idx]) {
    path.push_back(grid_->CenterOf(idx / grid_->width(), idx % grid_->width()));
  }
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace mnemo::geometry
