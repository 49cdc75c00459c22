#include "geometry/grid.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

namespace mnemo::geometry {
namespace {

// Dijkstra's queue, exact: it pops the least (distance, cell) pair first, as a binary heap of
// those pairs does, so the order of equal distances, and with it every parent and every float
// sum, is the same. A radix heap on the distance (Ahuja et al. 1990) can, because Dijkstra's
// distances are monotone: nothing pushed is nearer than the last popped (every step adds a
// positive length). A key is the distance's bits (a non-negative float orders as its bits) above
// the cell. Keys of the last popped distance wait in bucket 0, sorted by cell; nothing joins them
// while they drain.
class RadixQueue {
 public:
  static uint64_t Key(float d, int cell) {
    uint32_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    return (static_cast<uint64_t>(bits) << 32) | static_cast<uint32_t>(cell);
  }
  static float Distance(uint64_t key) {
    const uint32_t bits = static_cast<uint32_t>(key >> 32);
    float d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  static int Cell(uint64_t key) { return static_cast<int>(static_cast<uint32_t>(key)); }

  bool empty() const { return size_ == 0; }
  void Push(uint64_t key) {
    buckets_[BucketOf(key)].push_back(key);
    ++size_;
  }
  uint64_t Pop() {  // requires !empty()
    if (buckets_[0].empty()) {
      int b = 1;
      while (buckets_[b].empty()) ++b;
      last_ = *std::min_element(buckets_[b].begin(), buckets_[b].end()) >> 32;
      for (uint64_t k : buckets_[b]) buckets_[BucketOf(k)].push_back(k);
      buckets_[b].clear();
      std::sort(buckets_[0].begin(), buckets_[0].end(), std::greater<uint64_t>());  // least cell last
    }
    const uint64_t k = buckets_[0].back();
    buckets_[0].pop_back();
    --size_;
    return k;
  }

 private:
  // Bucket b > 0 holds distances whose highest bit differing from the last popped is bit b - 1.
  int BucketOf(uint64_t key) const {
    const uint32_t diff = static_cast<uint32_t>(key >> 32) ^ last_;
    return diff == 0 ? 0 : 32 - __builtin_clz(diff);
  }
  std::vector<uint64_t> buckets_[33];
  uint32_t last_ = 0;
  size_t size_ = 0;
};

}  // namespace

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
    : grid_(&grid), dist_(static_cast<size_t>(grid.width()) * grid.height(), kUnreachable), parent_(dist_.size(), -1) {
  Search(start, nullptr);
}

DistanceField::DistanceField(const OccupancyGrid& grid, const Eigen::Vector2d& start, const std::vector<int>& settle)
    : grid_(&grid), dist_(static_cast<size_t>(grid.width()) * grid.height(), kUnreachable), parent_(dist_.size(), -1) {
  Search(start, &settle);
}

void DistanceField::Search(const Eigen::Vector2d& start, const std::vector<int>* settle) {
  const OccupancyGrid& grid = *grid_;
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
  // Dijkstra runs on a copy of the grid with a border of blocked cells (a neighbour's test is one
  // load, with no bounds check) and keeps its cells by their index in that copy, so it never
  // divides to find a row (Dijkstra here was a tenth of a rollout's CPU, measured with perf). A
  // padded index grows with the grid's index, so the queue's order, and with it every tie, every
  // float sum and every parent, is what a plain Dijkstra on (distance, cell) gives (a test holds
  // it to one).
  const int w = grid.width(), h = grid.height(), pw = w + 2;
  const size_t padded = static_cast<size_t>(pw) * (h + 2);
  std::vector<uint8_t> blocked(padded, 1);
  std::vector<float> dist(padded, kUnreachable);
  std::vector<int8_t> came_by(padded, -1);  // the step k that reached the cell
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) blocked[static_cast<size_t>(i + 1) * pw + j + 1] = grid.cells()[grid.Index(i, j)] != 0;
  }
  const float res = static_cast<float>(grid.resolution());
  const float diag = res * 1.41421356f;
  static const int kDi[8] = {-1, 1, 0, 0, -1, -1, 1, 1};
  static const int kDj[8] = {0, 0, -1, 1, -1, 1, -1, 1};
  int step[8], padded_step[8];
  for (int k = 0; k < 8; ++k) {
    step[k] = kDi[k] * w + kDj[k];
    padded_step[k] = kDi[k] * pw + kDj[k];
  }
  // Cells still to settle, when only some are wanted: a cell's distance is final when it leaves
  // the queue (every later one is at least as far), and so are its parents.
  std::vector<uint8_t> wanted;
  size_t unsettled = 0;
  if (settle) {
    wanted.assign(padded, 0);
    for (int idx : *settle) {
      if (idx < 0 || idx >= w * h) continue;
      const size_t q = static_cast<size_t>(idx / w + 1) * pw + idx % w + 1;
      if (blocked[q] || wanted[q]) continue;
      wanted[q] = 1;
      ++unsettled;
    }
  }
  RadixQueue open;
  const int from = (s.x() + 1) * pw + s.y() + 1;
  dist[from] = 0.0f;
  open.Push(RadixQueue::Key(0.0f, from));
  while (!open.empty() && (!settle || unsettled > 0)) {
    const uint64_t key = open.Pop();
    const float d = RadixQueue::Distance(key);
    const int p = RadixQueue::Cell(key);
    if (d > dist[p]) continue;
    if (settle && wanted[p] && --unsettled == 0) break;
    for (int k = 0; k < 8; ++k) {
      const int q = p + padded_step[k];
      if (blocked[q]) continue;
      // No corner cutting: a diagonal step needs both orthogonal neighbours free.
      if (k >= 4 && (blocked[p + kDi[k] * pw] || blocked[p + kDj[k]])) continue;
      const float nd = d + (k < 4 ? res : diag);
      if (nd < dist[q]) {
        dist[q] = nd;
        came_by[q] = static_cast<int8_t>(k);
        open.Push(RadixQueue::Key(nd, q));
      }
    }
  }
  for (int i = 0; i < h; ++i) {
    for (int j = 0; j < w; ++j) {
      const size_t q = static_cast<size_t>(i + 1) * pw + j + 1;
      const int idx = grid.Index(i, j);
      dist_[idx] = dist[q];
      if (came_by[q] >= 0) parent_[idx] = idx - step[came_by[q]];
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
