#pragma once
// The planner's picture of a home's receptacles from its static map: where the robot stands to
// search each one (its access point: reachable free floor within approach distance of the
// footprint) and shortest-path distances between them, precomputed once per home.
#include <optional>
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
  /// Another side of receptacle `i` to look at it from: the reachable free cell within approach
  /// of its footprint, with nothing of the static map between it and the footprint, farthest from
  /// `stood` (where the robot looked from before) and at least `min_apart_m` from it; nullopt
  /// when there is none. A detector's misses persist per viewpoint: a second look from where the
  /// first was taken sees what the first saw. Metres, map frame.
  std::optional<Eigen::Vector2d> OtherSide(int i, const Eigen::Vector2d& stood, double min_apart_m) const;
  /// The point of receptacle `i`'s footprint nearest `p` (map frame, metres).
  Eigen::Vector2d NearestOnFootprint(int i, const Eigen::Vector2d& p) const;
  const geometry::OccupancyGrid& nav_grid() const { return nav_; }

 private:
  std::vector<ReceptacleInfo> receptacles_;
  geometry::OccupancyGrid nav_;
  std::vector<Eigen::Vector2d> access_;
  std::vector<int> access_cells_;      // nav_ cells of the reachable access points: all a search needs
  std::vector<bool> reachable_;
  std::vector<double> between_;
  geometry::OccupancyGrid raw_;        // the static map as given: walls and furniture, not inflated
  std::vector<uint8_t> reach_cells_;   // nav_ cells reachable from the start, 1 each
  double approach_m_;
};

}  // namespace mnemo::planning
