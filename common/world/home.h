#pragma once
// A generated home: floor plan, furniture (the receptacles), objects and their initial placement.
// World frame: x east, y north, z up, metres; the floor is z = 0.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/text.h"
#include "geometry/grid.h"
#include "world/household_stats.h"

namespace mnemo::world {

using geometry::DistanceField;
using geometry::OccupancyGrid;

struct Room {
  std::string id;  ///< "kitchen_1", "bedroom_2", ...
  RoomType type;
  Eigen::AlignedBox2d box;
};

struct Door {
  std::string id;
  int room_a, room_b;
  Eigen::Vector2d center;
  bool wall_along_x;  ///< the wall it sits in runs along x (door crosses it along y)
  double width;
};

enum class ReceptacleKind { kSurface, kContainer };

struct Furniture {
  std::string id;    ///< "counter_top_1"
  std::string type;  ///< ProcTHOR type, "CounterTop"
  int room;
  Eigen::AlignedBox3d box;  ///< world-aligned bounds (yaw is 0 or 90 degrees, folded into the box)
  double yaw;               ///< radians, the direction its front faces
  ReceptacleKind kind;
  bool openable;
  bool mounted = false;  ///< hangs on a wall (towel holders): things hang from it, no size limit
};

enum class Relation { kOn, kIn, kHeld };
const char* RelationName(Relation r);  // "on", "in", "held"

struct Object {
  std::string id;    ///< "mug_3"
  std::string type;  ///< "Mug"
  Eigen::Vector3d size;
};

/// Where an object is: on/in a furniture (index), or held by the robot.
struct Placement {
  int furniture = -1;
  Relation relation = Relation::kOn;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< centre, world
};

struct Wall {
  Eigen::AlignedBox3d box;
};

struct Home {
  uint64_t seed = 0;
  std::string id;
  Eigen::AlignedBox2d bounds;
  std::vector<Room> rooms;
  std::vector<Door> doors;
  std::vector<Wall> walls;
  std::vector<Furniture> furniture;
  std::vector<Object> objects;
  std::vector<Placement> initial;    ///< per object
  std::vector<bool> initially_open;  ///< per furniture
  OccupancyGrid grid;                ///< walls and furniture footprints, 5 cm
  Eigen::Vector2d start;             ///< robot start, free and connected to every receptacle
  double wall_height = 2.5;
  /// This home's (perturbed) chance that one receptacle of a type holds an object type, as used
  /// to place the objects. Privileged: for the simulator and oracle baselines only.
  std::map<std::pair<std::string, std::string>, double> placement_p;

  int RoomAt(const Eigen::Vector2d& p) const;  ///< index, -1 outside
  int FindFurniture(const std::string& id) const;
  int FindObject(const std::string& id) const;
};

struct HomeOptions {
  int min_rooms = 3;
  int max_rooms = 8;
  /// Per-home log-normal perturbation of the receptacle -> object probabilities (sigma of the
  /// log multiplier); 0 reproduces the tables exactly.
  double perturbation = 0.5;
  double resolution = 0.05;    ///< grid cell, metres
  double robot_radius = 0.25;  ///< metres, for reachability
};

/// Same seed and options, same home, bit for bit.
Home GenerateHome(uint64_t seed, const HomeOptions& options = {},
                  const HouseholdStats& stats = HouseholdStats::Default());

using mnemo::SnakeCase;  // "CounterTop" -> "counter_top" (common/core/text.h)

}  // namespace mnemo::world
