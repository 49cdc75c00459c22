#pragma once
// Occupancy grid and shortest paths on it. Cells are square, `resolution` metres; cell (row i,
// column j) covers [origin.x + j*res, origin.x + (j+1)*res) x [origin.y + i*res, ...), world frame.
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mnemo::geometry {

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  OccupancyGrid(const Eigen::Vector2d& origin, double resolution, int width, int height)
      : origin_(origin), resolution_(resolution), width_(width), height_(height),
        cells_(static_cast<size_t>(width) * height, 0) {}

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  const Eigen::Vector2d& origin() const { return origin_; }
  bool InBounds(int i, int j) const { return i >= 0 && j >= 0 && i < height_ && j < width_; }
  int Index(int i, int j) const { return i * width_ + j; }
  bool Occupied(int i, int j) const { return !InBounds(i, j) || cells_[Index(i, j)] != 0; }
  bool OccupiedAt(const Eigen::Vector2d& p) const;
  void Set(int i, int j, bool occupied) { if (InBounds(i, j)) cells_[Index(i, j)] = occupied ? 1 : 0; }
  /// Marks (or clears) every cell whose centre lies in `box` (world, metres).
  void FillBox(const Eigen::AlignedBox2d& box, bool occupied);
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const;  ///< (i, j)
  Eigen::Vector2d CenterOf(int i, int j) const;
  /// A copy with every cell within `radius` metres of an occupied cell occupied (robot footprint).
  OccupancyGrid Inflated(double radius) const;
  const std::vector<uint8_t>& cells() const { return cells_; }

 private:
  Eigen::Vector2d origin_{0, 0};
  double resolution_ = 0.05;
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> cells_;  // 0 free, 1 occupied
};

/// Shortest-path distances (metres, 8-connected, diagonal sqrt(2)*res) from one start cell over
/// the free cells of a grid (Dijkstra). Unreachable cells are +inf.
class DistanceField {
 public:
  static constexpr float kUnreachable = std::numeric_limits<float>::infinity();
  DistanceField(const OccupancyGrid& grid, const Eigen::Vector2d& start);
  /// The same search, stopped once every free cell of `settle` (grid indices) has its final
  /// distance. Those cells' distances and paths are the full field's, bit for bit; any other
  /// cell's may be too high (not yet final) or unreachable. Callers read `settle` only.
  DistanceField(const OccupancyGrid& grid, const Eigen::Vector2d& start, const std::vector<int>& settle);

  float At(int i, int j) const { return grid_->InBounds(i, j) ? dist_[grid_->Index(i, j)] : kUnreachable; }
  float At(const Eigen::Vector2d& p) const;
  /// The path from the start to cell (i, j), as world points (cell centres), start first; empty
  /// when unreachable.
  std::vector<Eigen::Vector2d> PathTo(int i, int j) const;
  const OccupancyGrid& grid() const { return *grid_; }
  /// The start lies on free floor, or within kSnapCells of it (then snapped()).
  bool start_valid() const { return start_valid_; }
  bool snapped() const { return snapped_; }
  static constexpr int kSnapCells = 6;

 private:
  void Search(const Eigen::Vector2d& start, const std::vector<int>* settle);  // settle: null for every cell

  const OccupancyGrid* grid_;  // borrowed; must outlive the field
  std::vector<float> dist_;
  std::vector<int> parent_;
  bool start_valid_ = false;
  bool snapped_ = false;
};

}  // namespace mnemo::geometry
