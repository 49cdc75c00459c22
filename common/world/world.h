#pragma once
// The simulated robot in a generated home: skills with preconditions and failure reasons, an
// optional person who moves objects, snapshot/restore for branching rollouts. No DDS, no
// rendering: camera_source renders the poses a skill passes through.
#include <limits>
#include <optional>
#include <string>

#include "core/failure_cause.h"
#include <vector>

#include <Eigen/Geometry>

#include "world/home.h"
#include "world/rng.h"

namespace mnemo::world {

enum class Skill { kNavigate, kExplore, kOpen, kClose, kPick, kPlace, kWait, kDone };
const char* SkillName(Skill s);                         ///< "navigate", ...
std::optional<Skill> ParseSkillName(const std::string& name);  ///< case-insensitive

struct SkillCall {
  Skill skill;
  std::vector<std::string> args;  ///< Navigate[entity], Explore[room], Place[object, on|within, furniture]
  /// Where the first argument is believed to be (world, metres). When set, an object argument is
  /// resolved to the object there, as a real robot would act on what it finds at a location:
  /// the memory's names are its own. With a receptacle to navigate to: the point of it to stand
  /// by (its other side, for a second look).
  std::optional<Eigen::Vector3d> target_position;
};

/// Robot base on the floor: position (metres, world) and heading (radians, from +x).
struct RobotPose {
  Eigen::Vector2d xy{0, 0};
  double yaw = 0;
  /// Camera pitch for this view (radians, down positive); NaN: WorldOptions::camera_pitch.
  double pitch = std::numeric_limits<double>::quiet_NaN();
};

struct SkillOutcome {
  bool success = false;
  FailureCause cause = FailureCause::kNone;  ///< why it failed, as a type
  /// Why it failed in words, empty on success. It names only what the robot perceives (its own
  /// names, the map's furniture), never a true object id or distance.
  std::string reason;
  double travel_m = 0;            ///< path length driven
  std::vector<RobotPose> views;   ///< poses passed through, in order; a frame is rendered at each
  /// The floor path the base drove, start to stop (world frame, metres; empty when it did not
  /// move). For drawing the route actually driven; the frames follow `views`.
  std::vector<Eigen::Vector2d> route;
  std::vector<std::string> moved_by_person;  ///< objects the person moved after this skill
  /// A pick that found nothing of the commanded category at the commanded position: the
  /// nearest exposed object the camera sees from where the robot stands, within
  /// WorldOptions::look_radius_m of that position (-1: none), and its true type. What the robot's
  /// close look reports of it is the detector's business (world::CloseLook), with its errors.
  int seen_object = -1;
  std::string seen_instead;
};

/// The robot's localisation estimate: its error is an Ornstein-Uhlenbeck process in x, y and
/// heading, so it is correlated over seconds (it does not average away over neighbouring frames)
/// and stationary (it does not drift without bound, as with a map-based localiser). The estimate
/// is est = truth + error; memory and planner only ever see the estimate.
struct LocalisationOptions {
  bool enabled = true;
  double sigma_xy_m = 0.05;       ///< stationary standard deviation per axis, metres
  double sigma_yaw_rad = 0.035;   ///< stationary standard deviation of heading, radians (2 degrees)
  double correlation_s = 5.0;     ///< time constant of the error, seconds
  double seconds_per_view = 0.5;  ///< simulated time between two rendered views
};

struct WorldOptions {
  double robot_radius = 0.25;   ///< metres, footprint for navigation
  double approach_m = 0.7;      ///< Navigate stops within this of a receptacle's footprint
  double reach_m = 1.0;         ///< Pick/Place/Open/Close need the target within this of the base
  double camera_height = 1.2;   ///< metres above the floor
  double camera_pitch = 0.35;   ///< radians, looking down
  double view_spacing_m = 0.4;  ///< a view every this far along a path
  /// Chance per skill execution that the simulated person moves one object to another
  /// receptacle (0 disables the person).
  double person_rate = 0.0;
  uint64_t seed = 0;            ///< person and placement randomness
  LocalisationOptions localisation;
  /// Pick takes an object of the commanded category within this of the commanded position
  /// (metres, after the localisation error): a grasp planner looks near where it was sent.
  double pick_radius_m = 0.5;
  /// A failed pick reports what the camera sees at the spot (SkillOutcome::seen_instead) only
  /// for an object this close to the commanded position: farther, it is a neighbour, and the
  /// entity may be of something else the robot cannot see from here.
  double look_radius_m = 0.15;
};

/// Everything that changes during an episode; copyable, so a snapshot is a value.
struct WorldState {
  RobotPose robot;
  int held = -1;                       ///< object index in the hand, -1 none
  std::vector<Placement> placements;   ///< per object
  std::vector<bool> open;              ///< per furniture
  uint32_t steps = 0;                  ///< skills executed
  double odometry_m = 0;
  bool done = false;
  uint64_t rng_state = 0;
  /// Localisation error (estimate - truth): x, y in metres, heading in radians.
  Eigen::Vector3d loc_error = Eigen::Vector3d::Zero();
  uint64_t loc_rng_state = 0;
};

class World {
 public:
  World(Home home, const WorldOptions& options = {});

  const Home& home() const { return home_; }
  const WorldState& state() const { return state_; }
  const WorldOptions& options() const { return options_; }
  const OccupancyGrid& nav_grid() const { return nav_; }

  /// Runs one skill; on failure the state is unchanged except the step count (a failed call
  /// still costs a step) and what the person did.
  SkillOutcome Execute(const SkillCall& call);

  WorldState Snapshot() const { return state_; }
  /// False (and nothing changed) when the snapshot does not fit this home.
  bool Restore(const WorldState& snapshot);

  /// world_T_base: the base on the floor (z = 0) at the robot's true position and heading.
  Eigen::Isometry3d BasePose() const;
  /// What the robot believes: the base and camera poses with the localisation error applied.
  Eigen::Isometry3d EstimatedBasePose() const;
  Eigen::Isometry3d EstimatedCameraPose(const RobotPose& view) const;
  /// A map-frame point as the robot believes it, to where it really is relative to the robot
  /// now: a goal given in the estimate lands where the error puts it.
  Eigen::Vector3d MapToTrue(const Eigen::Vector3d& map_point) const;
  /// Advances the localisation error by `seconds` of simulated time (called per rendered view).
  void AdvanceLocalisation(double seconds);
  /// Objects the camera has seen from where the base now stands; Pick needs its object among
  /// them. Not part of the state: the renderer sets it. Unset: everything exposed counts.
  void SetInView(std::optional<std::vector<int>> objects) { in_view_ = std::move(objects); }
  /// world_T_camera for a base pose: optical frame (x right, y down, z forward).
  Eigen::Isometry3d CameraPose(const RobotPose& base) const;
  Eigen::Isometry3d CameraPose() const { return CameraPose(state_.robot); }

  /// Object is neither held nor inside a closed container.
  bool ObjectExposed(int object) const;
  /// Object position, following the gripper when held.
  Eigen::Vector3d ObjectPosition(int object) const;
  /// The arm can get the object from where the base stands: its receptacle is within reach and
  /// the object no deeper inside it than the arm extends.
  bool CanReach(int object) const;
  /// Metres from the robot base to a receptacle's footprint (2D).
  double DistanceToFurniture(int furniture) const;
  /// Shortest-path metres from `from` to the nearest approach cell of `furniture`; +inf if none.
  double PathDistance(const Eigen::Vector2d& from, int furniture) const;

 private:
  struct Goal {
    Eigen::Vector2d face;  // point to face on arrival
    Eigen::AlignedBox2d box;
    double within;         // stop within this of box
  };
  /// `field`: distances from the robot's position when the caller has them already.
  // One skill each, for Execute (`usage` prefixes its failure reasons: "pick: ").
  SkillOutcome DoNavigate(const SkillCall& call, const std::string& usage);
  SkillOutcome DoExplore(const SkillCall& call, const std::string& usage);
  SkillOutcome DoOpenClose(const SkillCall& call, const std::string& usage);
  SkillOutcome DoPick(const SkillCall& call, const std::string& usage);
  SkillOutcome DoPlace(const SkillCall& call, const std::string& usage);
  SkillOutcome NavigateTo(const Goal& goal, const DistanceField* field = nullptr);
  SkillOutcome Explore(int room);
  void PersonActs(SkillOutcome* outcome);
  bool PlaceOn(int object, int furniture, Relation relation, bool near_robot);
  int FurnitureByName(const std::string& name) const;
  int ObjectByName(const std::string& name) const;
  /// The object a call's first argument means: by position when given, else by id; -1 if none.
  int ResolveObject(const SkillCall& call) const;

  /// Estimated pose of a base pose (xy + error, yaw + error).
  RobotPose Estimated(const RobotPose& p) const;

  /// Exposed objects (not the held one) within `radius` of a true point, nearest first, as
  /// (distance m, object index); only those in the in-view set when `in_view_only`.
  std::vector<std::pair<double, int>> ObjectsNear(const Eigen::Vector3d& p, double radius, bool in_view_only) const;

  Home home_;
  WorldOptions options_;
  OccupancyGrid nav_;  // home_.grid inflated by the robot radius
  WorldState state_;
  Rng rng_;
  std::optional<std::vector<int>> in_view_;
};

}  // namespace mnemo::world
