#include "world/world.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace mnemo::world {
namespace {

double PointBoxDistance(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& b) {
  return (b.min() - p).cwiseMax(p - b.max()).cwiseMax(0.0).norm();
}

Eigen::AlignedBox2d Footprint(const Eigen::AlignedBox3d& b) {
  return Eigen::AlignedBox2d(b.min().head<2>(), b.max().head<2>());
}

// Whether the floor segment a-b (metres) passes through a wall's footprint: slab test of the
// segment against each wall box.
bool WallBetween(const std::vector<Wall>& walls, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  for (const auto& w : walls) {
    double t0 = 0, t1 = 1;
    bool miss = false;
    for (int k = 0; k < 2 && !miss; ++k) {
      const double lo = w.box.min()[k], hi = w.box.max()[k];
      if (std::abs(d[k]) < 1e-12) {
        miss = a[k] < lo || a[k] > hi;
        continue;
      }
      double ta = (lo - a[k]) / d[k], tb = (hi - a[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      miss = t0 > t1;
    }
    if (!miss) return true;
  }
  return false;
}

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

SkillOutcome Fail(FailureCause cause, std::string reason) {
  SkillOutcome o;
  o.success = false;
  o.cause = cause;
  o.reason = std::move(reason);
  return o;
}

}  // namespace

const char* SkillName(Skill s) {
  switch (s) {
    case Skill::kNavigate: return "navigate";
    case Skill::kExplore: return "explore";
    case Skill::kOpen: return "open";
    case Skill::kClose: return "close";
    case Skill::kPick: return "pick";
    case Skill::kPlace: return "place";
    case Skill::kWait: return "wait";
    case Skill::kDone: return "done";
  }
  return "?";
}

std::optional<Skill> ParseSkillName(const std::string& name) {
  const std::string n = Lower(name);
  for (Skill s : {Skill::kNavigate, Skill::kExplore, Skill::kOpen, Skill::kClose, Skill::kPick, Skill::kPlace,
                  Skill::kWait, Skill::kDone}) {
    if (n == SkillName(s)) return s;
  }
  return std::nullopt;
}

World::World(Home home, const WorldOptions& options)
    : home_(std::move(home)), options_(options), nav_(home_.grid.Inflated(options.robot_radius)), rng_(options.seed) {
  state_.robot.xy = home_.start;
  state_.placements = home_.initial;
  state_.open = home_.initially_open;
  state_.rng_state = rng_.state();
  // The error starts drawn from its stationary distribution: a robot is never perfectly localised.
  Rng loc(options_.seed ^ 0x10ca11ull);
  const auto& lo = options_.localisation;
  if (lo.enabled) state_.loc_error = {loc.Normal(0, lo.sigma_xy_m), loc.Normal(0, lo.sigma_xy_m), loc.Normal(0, lo.sigma_yaw_rad)};
  state_.loc_rng_state = loc.state();
}

void World::AdvanceLocalisation(double seconds) {
  const auto& lo = options_.localisation;
  if (!lo.enabled || !(seconds > 0)) return;
  Rng rng;
  rng.set_state(state_.loc_rng_state);
  // Exact discretisation of the OU process: e' = a e + sqrt(1 - a^2) sigma n.
  const double a = std::exp(-seconds / lo.correlation_s), b = std::sqrt(1 - a * a);
  state_.loc_error.x() = a * state_.loc_error.x() + b * rng.Normal(0, lo.sigma_xy_m);
  state_.loc_error.y() = a * state_.loc_error.y() + b * rng.Normal(0, lo.sigma_xy_m);
  state_.loc_error.z() = a * state_.loc_error.z() + b * rng.Normal(0, lo.sigma_yaw_rad);
  state_.loc_rng_state = rng.state();
}

RobotPose World::Estimated(const RobotPose& p) const {
  RobotPose e = p;
  e.xy += state_.loc_error.head<2>();
  e.yaw += state_.loc_error.z();
  return e;
}

Eigen::Isometry3d World::EstimatedBasePose() const {
  const RobotPose e = Estimated(state_.robot);
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(e.xy.x(), e.xy.y(), 0);
  b.linear() = Eigen::AngleAxisd(e.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return b;
}

Eigen::Isometry3d World::EstimatedCameraPose(const RobotPose& view) const { return CameraPose(Estimated(view)); }

Eigen::Vector3d World::MapToTrue(const Eigen::Vector3d& p) const {
  // est(q) = robot + d + R(dyaw) (q - robot) maps true points to believed ones; this inverts it.
  const Eigen::Vector2d robot = state_.robot.xy;
  const Eigen::Rotation2Dd undo(-state_.loc_error.z());
  const Eigen::Vector2d xy = robot + undo * (p.head<2>() - robot - state_.loc_error.head<2>());
  return {xy.x(), xy.y(), p.z()};
}

std::vector<std::pair<double, int>> World::ObjectsNear(const Eigen::Vector3d& p, double radius, bool in_view_only) const {
  std::vector<std::pair<double, int>> near;
  if (in_view_only && !in_view_) return near;
  for (size_t o = 0; o < home_.objects.size(); ++o) {
    const int oi = static_cast<int>(o);
    if (oi == state_.held || !ObjectExposed(oi)) continue;
    if (in_view_only && std::find(in_view_->begin(), in_view_->end(), oi) == in_view_->end()) continue;
    const double d = (ObjectPosition(oi) - p).norm();
    if (d <= radius) near.push_back({d, oi});
  }
  std::sort(near.begin(), near.end());
  return near;
}

bool World::Restore(const WorldState& snapshot) {
  if (snapshot.placements.size() != home_.objects.size() || snapshot.open.size() != home_.furniture.size() ||
      snapshot.held >= static_cast<int>(home_.objects.size()) || !std::isfinite(snapshot.robot.xy.x()) ||
      !std::isfinite(snapshot.robot.xy.y()) || !std::isfinite(snapshot.robot.yaw)) {
    return false;
  }
  state_ = snapshot;
  rng_.set_state(snapshot.rng_state);
  return true;
}

Eigen::Isometry3d World::BasePose() const {
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(state_.robot.xy.x(), state_.robot.xy.y(), 0);
  b.linear() = Eigen::AngleAxisd(state_.robot.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return b;
}

Eigen::Isometry3d World::CameraPose(const RobotPose& base) const {
  // Optical frame: z forward along the heading, pitched down; x right; y down.
  const Eigen::Vector3d forward(std::cos(base.yaw), std::sin(base.yaw), 0.0);
  const Eigen::Vector3d up(0, 0, 1);
  const Eigen::Vector3d left = up.cross(forward);
  const double tilt = std::isnan(base.pitch) ? options_.camera_pitch : base.pitch;
  const Eigen::AngleAxisd pitch(tilt, left);  // rotate forward towards the floor
  const Eigen::Vector3d z = (pitch * forward).normalized();
  const Eigen::Vector3d x = -left;
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = x;
  t.linear().col(1) = y;
  t.linear().col(2) = z;
  t.translation() = Eigen::Vector3d(base.xy.x(), base.xy.y(), options_.camera_height);
  return t;
}

bool World::ObjectExposed(int object) const {
  if (object == state_.held) return false;
  const auto& pl = state_.placements[object];
  if (pl.relation == Relation::kIn && pl.furniture >= 0 && !state_.open[pl.furniture]) return false;
  return true;
}

Eigen::Vector3d World::ObjectPosition(int object) const {
  if (object == state_.held) {
    const Eigen::Vector2d ahead = state_.robot.xy + 0.3 * Eigen::Vector2d(std::cos(state_.robot.yaw), std::sin(state_.robot.yaw));
    return {ahead.x(), ahead.y(), 0.8};
  }
  return state_.placements[object].position;
}

// How far inside its receptacle's footprint an object sits (0 at the edge), metres.
static double DepthInside(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& fp) {
  const Eigen::Vector2d d = (p - fp.min()).cwiseMin(fp.max() - p);
  return std::max(0.0, std::min(d.x(), d.y()));
}

bool World::CanReach(int object) const {
  if (object == state_.held) return true;
  const auto& pl = state_.placements[object];
  const double dist = (pl.position.head<2>() - state_.robot.xy).norm();
  if (pl.furniture < 0) return dist <= options_.reach_m;
  const auto fp = Footprint(home_.furniture[pl.furniture].box);
  return DistanceToFurniture(pl.furniture) <= options_.reach_m &&
         dist <= options_.reach_m + 0.3 + DepthInside(pl.position.head<2>(), fp);
}

double World::DistanceToFurniture(int f) const { return PointBoxDistance(state_.robot.xy, Footprint(home_.furniture[f].box)); }

double World::PathDistance(const Eigen::Vector2d& from, int furniture) const {
  DistanceField field(nav_, from);
  const auto fp = Footprint(home_.furniture[furniture].box);
  const auto lo = nav_.CellOf(fp.min() - Eigen::Vector2d::Constant(options_.approach_m));
  const auto hi = nav_.CellOf(fp.max() + Eigen::Vector2d::Constant(options_.approach_m));
  float best = DistanceField::kUnreachable;
  for (int i = lo.x(); i <= hi.x(); ++i) {
    for (int j = lo.y(); j <= hi.y(); ++j) {
      if (PointBoxDistance(nav_.CenterOf(i, j), fp) <= options_.approach_m) best = std::min(best, field.At(i, j));
    }
  }
  return best;
}

int World::FurnitureByName(const std::string& name) const { return home_.FindFurniture(Lower(name)); }
int World::ObjectByName(const std::string& name) const { return home_.FindObject(Lower(name)); }

int World::ResolveObject(const SkillCall& call) const {
  if (call.args.empty()) return -1;
  if (!call.target_position) return ObjectByName(call.args[0]);
  // "mug_12" names a mug: the nearest exposed mug within the pick radius of where the robot
  // believes it is. Anything else there is not what was asked for.
  std::string category = Lower(call.args[0]);
  const auto us = category.find_last_of('_');
  if (us != std::string::npos && us + 1 < category.size() &&
      std::all_of(category.begin() + us + 1, category.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    category.resize(us);
  }
  const Eigen::Vector3d where = MapToTrue(*call.target_position);
  // The nearest one the camera sees from here wins; one it does not see is still returned (the
  // pick then fails saying so) when no seen one is near.
  int best = -1, best_seen = -1;
  double best_d = options_.pick_radius_m, best_seen_d = options_.pick_radius_m;
  for (size_t o = 0; o < home_.objects.size(); ++o) {
    const int oi = static_cast<int>(o);
    if (oi != state_.held && !ObjectExposed(oi)) continue;
    if (SnakeCase(home_.objects[o].type) != category) continue;
    const double d = (ObjectPosition(oi) - where).norm();
    if (d <= best_d) {
      best_d = d;
      best = oi;
    }
    const bool seen = !in_view_ || std::find(in_view_->begin(), in_view_->end(), oi) != in_view_->end();
    if (seen && d <= best_seen_d) {
      best_seen_d = d;
      best_seen = oi;
    }
  }
  return best_seen >= 0 ? best_seen : best;
}

SkillOutcome World::NavigateTo(const Goal& goal, const DistanceField* precomputed) {
  std::optional<DistanceField> own;
  if (!precomputed) {
    // Only the cells around the goal are read (below, up to goal.within + 0.4 m): the search
    // stops once they are settled.
    const auto lo = nav_.CellOf(goal.box.min() - Eigen::Vector2d::Constant(goal.within + 0.4));
    const auto hi = nav_.CellOf(goal.box.max() + Eigen::Vector2d::Constant(goal.within + 0.4));
    std::vector<int> around;
    for (int i = std::max(0, lo.x()); i <= std::min(nav_.height() - 1, hi.x()); ++i) {
      for (int j = std::max(0, lo.y()); j <= std::min(nav_.width() - 1, hi.y()); ++j) around.push_back(nav_.Index(i, j));
    }
    own.emplace(nav_, state_.robot.xy, around);
  }
  const DistanceField& field = precomputed ? *precomputed : *own;
  if (!field.start_valid()) {
    // The base ended up inside an inflated obstacle (a restored or noisy pose): step out first.
    return Fail(FailureCause::kNoPath, "robot pose is not on free floor");
  }
  // Where to stop: the nearest free cell (by path) within reach of the goal from which no wall
  // stands between the base and the goal. A robot that stops in the next room, a wall away from
  // the object, can neither see nor reach it. A goal with no such cell within reach looks 0.4 m
  // farther (a believed position deep in a corner); only where none is there either, the nearest
  // cell regardless of walls.
  struct Stop {
    int i = -1, j = -1;
    float d = DistanceField::kUnreachable;
  };
  auto choose = [&](double within, Stop* clear, Stop* walled) {
    const auto lo = nav_.CellOf(goal.box.min() - Eigen::Vector2d::Constant(within));
    const auto hi = nav_.CellOf(goal.box.max() + Eigen::Vector2d::Constant(within));
    for (int i = lo.x(); i <= hi.x(); ++i) {
      for (int j = lo.y(); j <= hi.y(); ++j) {
        const float d = field.At(i, j);
        if (d >= clear->d) continue;
        const Eigen::Vector2d c = nav_.CenterOf(i, j);
        if (PointBoxDistance(c, goal.box) > within) continue;
        Stop* into = WallBetween(home_.walls, c, c.cwiseMax(goal.box.min()).cwiseMin(goal.box.max())) ? walled : clear;
        if (d < into->d) *into = {i, j, d};
      }
    }
  };
  Stop clear, walled;
  choose(goal.within, &clear, &walled);
  if (clear.i < 0) {
    Stop clear_wider, walled_wider;
    choose(goal.within + 0.4, &clear_wider, &walled_wider);
    clear = clear_wider.i >= 0 ? clear_wider : walled.i >= 0 ? walled : walled_wider;
  }
  const int bi = clear.i, bj = clear.j;
  const float best = clear.d;
  if (bi < 0) return Fail(FailureCause::kNoPath, "no reachable free floor next to the target");
  const auto path = field.PathTo(bi, bj);
  SkillOutcome out;
  out.success = true;
  out.travel_m = best;
  if (path.size() > 1) out.route = path;
  double since = 0;
  for (size_t k = 1; k < path.size(); ++k) {
    since += (path[k] - path[k - 1]).norm();
    if (since >= options_.view_spacing_m) {
      since = 0;
      const Eigen::Vector2d dir = path[std::min(k + 2, path.size() - 1)] - path[k - 1];
      out.views.push_back({path[k], std::atan2(dir.y(), dir.x())});
    }
  }
  RobotPose final_pose;
  final_pose.xy = path.back();
  const Eigen::Vector2d to = goal.face - final_pose.xy;
  final_pose.yaw = to.norm() > 1e-6 ? std::atan2(to.y(), to.x()) : state_.robot.yaw;
  out.views.push_back(final_pose);
  // Arrived: look up and down too, so tall shelves and low tables are seen from up close.
  for (const auto& [dyaw, tilt] : {std::pair{0.0, 0.0}, {0.0, 0.75}, {-0.5, 0.35}, {0.5, 0.35}}) {
    RobotPose look = final_pose;
    look.yaw += dyaw;
    look.pitch = tilt;
    out.views.push_back(look);
  }
  state_.robot = final_pose;
  state_.odometry_m += best;
  return out;
}

SkillOutcome World::Explore(int room) {
  const auto& r = home_.rooms[room];
  Goal g{r.box.center(), Eigen::AlignedBox2d(r.box.center(), r.box.center()), 0.0};
  // The free cell nearest the centre, inside the room.
  double best = 1e18;
  bool any = false;
  DistanceField field(nav_, state_.robot.xy);
  for (int i = 0; i < nav_.height(); ++i) {
    for (int j = 0; j < nav_.width(); ++j) {
      const auto p = nav_.CenterOf(i, j);
      if (!r.box.contains(p) || !std::isfinite(field.At(i, j))) continue;
      const double d = (p - r.box.center()).squaredNorm();
      if (d < best) {
        best = d;
        g.box = Eigen::AlignedBox2d(p, p);
        any = true;
      }
    }
  }
  if (!any) return Fail(FailureCause::kNoPath, "room " + r.id + " is not reachable");
  // The centre as the robot believes it lies (the map is right; the robot's pose is not).
  const Eigen::Vector2d shift = MapToTrue(Eigen::Vector3d(g.face.x(), g.face.y(), 0)).head<2>() - g.face;
  if (!nav_.OccupiedAt(g.box.min() + shift)) g.box = Eigen::AlignedBox2d(g.box.min() + shift, g.box.max() + shift);
  g.within = nav_.resolution();
  SkillOutcome out = NavigateTo(g, &field);  // the same start: no second Dijkstra
  if (!out.success) return out;
  // Look around: eight headings, 45 degrees apart.
  for (int k = 1; k <= 8; ++k) {
    RobotPose p = state_.robot;
    p.yaw = state_.robot.yaw + k * M_PI / 4;
    out.views.push_back(p);
  }
  state_.robot.yaw = std::remainder(state_.robot.yaw + 2 * M_PI, 2 * M_PI);
  return out;
}

bool World::PlaceOn(int object, int furniture, Relation relation, bool near_robot) {
  const auto& f = home_.furniture[furniture];
  const auto fp = Footprint(f.box);
  const Eigen::Vector3d size = home_.objects[object].size;
  const double margin = relation == Relation::kIn ? 0.08 : 0.01;
  // Things may overhang a surface a little (a pillow on a small bed), never by more than half.
  const bool fits = size.x() + 2 * margin <= fp.sizes().x() && size.y() + 2 * margin <= fp.sizes().y();
  if (!f.mounted && !fits &&
      (relation == Relation::kIn || size.x() > 1.5 * fp.sizes().x() || size.y() > 1.5 * fp.sizes().y())) {
    return false;
  }
  // The nearest to the robot of a few random spots: an arm puts things down on its own side.
  Eigen::Vector2d c = fp.center();
  if (!f.mounted && fits) {
    double best = 1e18;
    for (int k = 0; k < (near_robot ? 6 : 1); ++k) {
      const Eigen::Vector2d q(rng_.Uniform(fp.min().x() + margin + size.x() / 2, fp.max().x() - margin - size.x() / 2),
                              rng_.Uniform(fp.min().y() + margin + size.y() / 2, fp.max().y() - margin - size.y() / 2));
      const double d = (q - state_.robot.xy).squaredNorm();
      if (d < best) {
        best = d;
        c = q;
      }
    }
  }
  const double z = relation == Relation::kIn ? f.box.min().z() + 0.1 + size.z() / 2 : f.box.max().z() + size.z() / 2;
  state_.placements[object] = {furniture, relation, Eigen::Vector3d(c.x(), c.y(), z)};
  return true;
}

void World::PersonActs(SkillOutcome* outcome) {
  if (options_.person_rate <= 0 || !rng_.Bernoulli(options_.person_rate)) return;
  std::vector<int> movable;
  for (size_t o = 0; o < home_.objects.size(); ++o) {
    if (ObjectExposed(static_cast<int>(o))) movable.push_back(static_cast<int>(o));
  }
  std::vector<int> surfaces;
  for (size_t f = 0; f < home_.furniture.size(); ++f) {
    if (home_.furniture[f].kind == ReceptacleKind::kSurface) surfaces.push_back(static_cast<int>(f));
  }
  if (movable.empty() || surfaces.size() < 2) return;
  const int o = movable[rng_.Index(movable.size())];
  for (int attempt = 0; attempt < 5; ++attempt) {
    const int f = surfaces[rng_.Index(surfaces.size())];
    if (f == state_.placements[o].furniture) continue;
    if (PlaceOn(o, f, Relation::kOn, /*near_robot=*/false)) {
      outcome->moved_by_person.push_back(home_.objects[o].id);
      return;
    }
  }
}

SkillOutcome World::DoNavigate(const SkillCall& call, const std::string& usage) {
  SkillOutcome out;
  if (call.args.size() != 1) {
    out = Fail(FailureCause::kBadCall, usage + "takes one entity");
    return out;
  }
  const int f = FurnitureByName(call.args[0]);
  const int o = f < 0 && !call.target_position ? ResolveObject(call) : -1;
  int room = -1;
  for (size_t r = 0; r < home_.rooms.size() && f < 0 && o < 0; ++r) {
    if (home_.rooms[r].id == Lower(call.args[0])) room = static_cast<int>(r);
  }
  if (f >= 0) {
    // The map's receptacle, driven to as the robot believes it lies.
    const auto fp = Footprint(home_.furniture[f].box);
    const Eigen::Vector2d shift = MapToTrue(Eigen::Vector3d(fp.center().x(), fp.center().y(), 0)).head<2>() - fp.center();
    Goal g{fp.center() + shift, Eigen::AlignedBox2d(fp.min() + shift, fp.max() + shift), options_.approach_m};
    if (call.target_position) {
      // A side of it: within approach of this point of it (map frame), still facing its
      // centre. A second look from another side than the first (the planner's choice).
      const Eigen::Vector2d p = MapToTrue(*call.target_position).head<2>();
      g.box = Eigen::AlignedBox2d(p, p);
    }
    out = NavigateTo(g);
  } else if (call.target_position) {
    // A place where the memory believes an object is: stand at the edge of the receptacle
    // under that point, within approach of the edge plus however deep inside it lies.
    const Eigen::Vector2d map_p = call.target_position->head<2>();
    double depth = 0;
    for (const auto& furn : home_.furniture) {
      const auto fp = Footprint(furn.box);
      if (fp.contains(map_p)) depth = std::max(depth, DepthInside(map_p, fp));
    }
    const Eigen::Vector2d p = MapToTrue(*call.target_position).head<2>();
    out = NavigateTo({p, Eigen::AlignedBox2d(p, p), options_.approach_m + depth});
  } else if (o >= 0) {
    if (o == state_.held) {
      out = Fail(FailureCause::kBadCall, usage + call.args[0] + " is in the hand");
      return out;
    }
    // By the world's own name (tests, scripted tours): where that object is.
    const Eigen::Vector2d p = state_.placements[o].position.head<2>();
    const int pf = state_.placements[o].furniture;
    const double depth = pf >= 0 ? DepthInside(p, Footprint(home_.furniture[pf].box)) : 0.0;
    out = NavigateTo({p, Eigen::AlignedBox2d(p, p), options_.approach_m + depth});
  } else if (room >= 0) {
    out = Explore(room);
    out.views.resize(out.views.empty() ? 0 : out.views.size() - 8);
  } else {
    out = Fail(FailureCause::kUnknownName, usage + "unknown entity '" + call.args[0] + "'");
  }
  return out;
}

SkillOutcome World::DoExplore(const SkillCall& call, const std::string& usage) {
  SkillOutcome out;
  int room = -1;
  for (size_t r = 0; r < home_.rooms.size() && call.args.size() == 1; ++r) {
    if (home_.rooms[r].id == Lower(call.args[0])) room = static_cast<int>(r);
  }
  out = room < 0 ? Fail(call.args.size() == 1 ? FailureCause::kUnknownName : FailureCause::kBadCall,
                        usage + (call.args.size() == 1 ? "unknown room '" + call.args[0] + "'" : "takes one room"))
                 : Explore(room);
  return out;
}

SkillOutcome World::DoOpenClose(const SkillCall& call, const std::string& usage) {
  SkillOutcome out;
  const bool opening = call.skill == Skill::kOpen;
  const int f = call.args.size() == 1 ? FurnitureByName(call.args[0]) : -1;
  if (f < 0) {
    out = Fail(call.args.size() == 1 ? FailureCause::kUnknownName : FailureCause::kBadCall,
               usage + (call.args.size() == 1 ? "unknown receptacle '" + call.args[0] + "'" : "takes one receptacle"));
  } else if (!home_.furniture[f].openable) {
    out = Fail(FailureCause::kNotOpenable, usage + call.args[0] + " cannot be opened or closed");
  } else if (DistanceToFurniture(f) > options_.reach_m) {
    out = Fail(FailureCause::kOutOfReach, usage + call.args[0] + " is out of reach");
  } else if (state_.open[f] == opening) {
    out = Fail(opening ? FailureCause::kAlreadyOpen : FailureCause::kAlreadyClosed,
               usage + call.args[0] + (opening ? " is already open" : " is already closed"));
  } else {
    state_.open[f] = opening;
    out.success = true;
  }
  return out;
}

SkillOutcome World::DoPick(const SkillCall& call, const std::string& usage) {
  SkillOutcome out;
  const int o = call.args.size() == 1 ? ResolveObject(call) : -1;
  if (o < 0) {
    // What the robot perceives, nothing more: its own name for the object and the radius it
    // was told; what a close look at the spot saw is the camera's to add (CloseLook).
    out = Fail(call.args.size() != 1 ? FailureCause::kBadCall : call.target_position ? FailureCause::kNotFound : FailureCause::kUnknownName,
               usage + (call.args.size() != 1 ? "takes one object"
                        : call.target_position ? "no " + call.args[0] + " within " +
                                                     std::to_string(static_cast<int>(options_.pick_radius_m * 100)) +
                                                     " cm of where it was expected"
                                               : "unknown object '" + call.args[0] + "'"));
    if (call.args.size() == 1 && call.target_position) {
      const auto seen = ObjectsNear(MapToTrue(*call.target_position), options_.look_radius_m, true);
      if (!seen.empty()) {
        out.seen_object = seen.front().second;
        out.seen_instead = home_.objects[out.seen_object].type;
      }
    }
  } else if (in_view_ && o != state_.held &&
             std::find(in_view_->begin(), in_view_->end(), o) == in_view_->end()) {
    out = Fail(FailureCause::kNotInView, usage + call.args[0] + " is not in view from here");
  } else if (state_.held >= 0) {
    out = Fail(FailureCause::kHandFull, usage + "the hand already holds something");
  } else if (!ObjectExposed(o)) {
    out = Fail(FailureCause::kInsideClosed, usage + call.args[0] + " is inside closed " + home_.furniture[state_.placements[o].furniture].id);
  } else if (!CanReach(o)) {
    out = Fail(FailureCause::kOutOfReach, usage + call.args[0] + " is out of reach");
  } else {
    state_.held = o;
    state_.placements[o].relation = Relation::kHeld;
    state_.placements[o].furniture = -1;
    out.success = true;
  }
  return out;
}

SkillOutcome World::DoPlace(const SkillCall& call, const std::string& usage) {
  SkillOutcome out;
  if (call.args.size() != 3) {
    out = Fail(FailureCause::kBadCall, usage + "takes object, on|within, receptacle");
    return out;
  }
  // The object to place is the one in the hand, whatever the memory calls it.
  const int o = call.target_position || ObjectByName(call.args[0]) < 0 ? state_.held : ObjectByName(call.args[0]);
  const std::string rel = Lower(call.args[1]);
  const int f = FurnitureByName(call.args[2]);
  if (o < 0) {
    out = Fail(FailureCause::kHandEmpty, usage + "the hand is empty");
  } else if (o != state_.held) {
    out = Fail(FailureCause::kNotHeld, usage + call.args[0] + " is not in the hand");
  } else if (rel != "on" && rel != "within" && rel != "in") {
    out = Fail(FailureCause::kBadCall, usage + "relation must be on or within, got '" + call.args[1] + "'");
  } else if (f < 0) {
    out = Fail(FailureCause::kUnknownName, usage + "unknown receptacle '" + call.args[2] + "'");
  } else {
    const auto& furn = home_.furniture[f];
    const bool within = rel != "on";
    if (within != (furn.kind == ReceptacleKind::kContainer)) {
      out = Fail(FailureCause::kWrongRelation, usage + "things go " + (within ? "on " : "within ") + furn.id + ", not " + rel);
    } else if (within && !state_.open[f]) {
      out = Fail(FailureCause::kClosed, usage + furn.id + " is closed");
    } else if (DistanceToFurniture(f) > options_.reach_m) {
      out = Fail(FailureCause::kOutOfReach, usage + furn.id + " is out of reach");
    } else if (!PlaceOn(o, f, within ? Relation::kIn : Relation::kOn, /*near_robot=*/true)) {
      out = Fail(FailureCause::kDoesNotFit, usage + call.args[0] + " does not fit on " + furn.id);
    } else {
      state_.held = -1;
      out.success = true;
    }
  }
  return out;
}

SkillOutcome World::Execute(const SkillCall& call) {
  rng_.set_state(state_.rng_state);
  ++state_.steps;
  SkillOutcome out;
  const std::string usage = std::string(SkillName(call.skill)) + ": ";
  if (state_.done) {
    out = Fail(FailureCause::kEpisodeDone, "episode is done");
  } else {
    switch (call.skill) {
      case Skill::kNavigate:
        out = DoNavigate(call, usage);
        break;
      case Skill::kExplore:
        out = DoExplore(call, usage);
        break;
      case Skill::kOpen:
      case Skill::kClose:
        out = DoOpenClose(call, usage);
        break;
      case Skill::kPick:
        out = DoPick(call, usage);
        break;
      case Skill::kPlace:
        out = DoPlace(call, usage);
        break;
      case Skill::kWait:
        out.success = call.args.empty();
        if (!out.success) out.reason = usage + "takes no arguments";
        break;
      case Skill::kDone:
        out.success = call.args.empty();
        if (out.success) state_.done = true;
        else out.reason = usage + "takes no arguments";
        break;
    }
  }
  if (out.success && out.views.empty()) out.views.push_back(state_.robot);
  PersonActs(&out);
  state_.rng_state = rng_.state();
  return out;
}

}  // namespace mnemo::world
