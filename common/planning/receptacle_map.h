#pragma once
// The planner's picture of a home's receptacles from its static map: where the robot stands to
// search each one (its access point: reachable free floor within approach distance of the
// footprint) and shortest-path distances between them, precomputed once per home.
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "geometry/grid.h"

namespace mnemo::planning {

struct ReceptacleInfo {
  std::string id;         ///< "counter_top_1"
  std::string type;       ///< "CounterTop"
  std::string room_type;  ///< "kitchen"
  Eigen::AlignedBox3d box;
  bool container = false;  ///< openable: must be opened to be searched
};

class ReceptacleMap {
 public:
  /// `grid`: the static map's occupancy (walls, furniture); `start`: a free point the robot can be
  /// at (reachability is judged from it). Metres.
  ReceptacleMap(const geometry::OccupancyGrid& grid, std::vector<ReceptacleInfo> receptacles, const Eigen::Vector2d& start,
                double robot_radius = 0.25, double approach_m = 0.7);

  const std::vector<ReceptacleInfo>& receptacles() const { return receptacles_; }
  int size() const { return static_cast<int>(receptacles_.size()); }
  int Find(const std::string& id) const;
  bool reachable(int i) const { return reachable_[i]; }
  const Eigen::Vector2d& access_point(int i) const { return access_[i]; }
  /// Path metres between access points; +inf if either is unreachable.
  double Between(int i, int j) const { return between_[static_cast<size_t>(i) * receptacles_.size() + j]; }
  /// Path metres from `p` to every receptacle's access point (one Dijkstra).
  std::vector<double> FromPoint(const Eigen::Vector2d& p) const;
  const geometry::OccupancyGrid& nav_grid() const { return nav_; }

 private:
  std::vector<ReceptacleInfo> receptacles_;
  geometry::OccupancyGrid nav_;
  std::vector<Eigen::Vector2d> access_;
  std::vector<bool> reachable_;
  std::vector<double> between_;
};

}  // namespace mnemo::planning
