#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "world/home.h"
#include "world/rng.h"

namespace mnemo::world {

const char* RelationName(Relation r) {
  switch (r) {
    case Relation::kOn: return "on";
    case Relation::kIn: return "in";
    case Relation::kHeld: return "held";
  }
  return "?";
}

int Home::RoomAt(const Eigen::Vector2d& p) const {
  for (size_t r = 0; r < rooms.size(); ++r) {
    if (rooms[r].box.contains(p)) return static_cast<int>(r);
  }
  return -1;
}

int Home::FindFurniture(const std::string& fid) const {
  for (size_t i = 0; i < furniture.size(); ++i) {
    if (furniture[i].id == fid) return static_cast<int>(i);
  }
  return -1;
}

int Home::FindObject(const std::string& oid) const {
  for (size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].id == oid) return static_cast<int>(i);
  }
  return -1;
}

namespace {

constexpr double kWallThickness = 0.1;
constexpr double kDoorWidth = 0.9;
constexpr double kMinRoomSide = 2.6;

// Fixtures mounted on a wall at this height rather than standing on the floor.
const std::set<std::string> kWallMounted = {"HandTowelHolder", "ToiletPaperHanger", "TowelHolder"};
// Receptacles whose contents are inside and hidden while closed. Box (CanOpen) is pickupable and
// Toilet's "CanOpen" is its lid, so of the ProcTHOR receptacle types only the fridge qualifies.
const std::set<std::string> kContainers = {"Fridge"};

struct Adjacency {
  int a, b;
  bool wall_along_x;  // shared wall runs along x (rooms stacked in y)
  double line;        // the wall's coordinate (y if along x, else x)
  double lo, hi;      // overlap along the wall
};

std::vector<Adjacency> FindAdjacencies(const std::vector<Room>& rooms, double min_overlap) {
  std::vector<Adjacency> out;
  for (size_t a = 0; a < rooms.size(); ++a) {
    for (size_t b = a + 1; b < rooms.size(); ++b) {
      const auto& A = rooms[a].box;
      const auto& B = rooms[b].box;
      auto add = [&](bool along_x, double line, double lo, double hi) {
        if (hi - lo >= min_overlap) out.push_back({int(a), int(b), along_x, line, lo, hi});
      };
      if (std::abs(A.max().x() - B.min().x()) < 1e-6 || std::abs(B.max().x() - A.min().x()) < 1e-6) {
        const double line = std::abs(A.max().x() - B.min().x()) < 1e-6 ? A.max().x() : A.min().x();
        add(false, line, std::max(A.min().y(), B.min().y()), std::min(A.max().y(), B.max().y()));
      }
      if (std::abs(A.max().y() - B.min().y()) < 1e-6 || std::abs(B.max().y() - A.min().y()) < 1e-6) {
        const double line = std::abs(A.max().y() - B.min().y()) < 1e-6 ? A.max().y() : A.min().y();
        add(true, line, std::max(A.min().x(), B.min().x()), std::min(A.max().x(), B.max().x()));
      }
    }
  }
  return out;
}

std::vector<Eigen::AlignedBox2d> SplitFloorPlan(Rng& rng, int n, double width, double height) {
  std::vector<Eigen::AlignedBox2d> parts{Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(width, height))};
  while (static_cast<int>(parts.size()) < n) {
    int best = -1;
    double best_area = 0;
    for (size_t i = 0; i < parts.size(); ++i) {
      const auto s = parts[i].sizes();
      if (std::max(s.x(), s.y()) >= 2 * kMinRoomSide && parts[i].volume() > best_area) {
        best = static_cast<int>(i);
        best_area = parts[i].volume();
      }
    }
    if (best < 0) break;
    const auto box = parts[best];
    const auto s = box.sizes();
    const bool split_x = s.x() >= s.y();
    const double len = split_x ? s.x() : s.y();
    const double t = std::clamp(rng.Uniform(0.38, 0.62) * len, kMinRoomSide, len - kMinRoomSide);
    Eigen::AlignedBox2d a = box, b = box;
    if (split_x) {
      a.max().x() = box.min().x() + t;
      b.min().x() = box.min().x() + t;
    } else {
      a.max().y() = box.min().y() + t;
      b.min().y() = box.min().y() + t;
    }
    parts[best] = a;
    parts.push_back(b);
  }
  return parts;
}

double PointBoxDistance(const Eigen::Vector2d& p, const Eigen::AlignedBox2d& b) {
  const Eigen::Vector2d d = (b.min() - p).cwiseMax(p - b.max()).cwiseMax(0.0);
  return d.norm();
}

Eigen::AlignedBox2d Footprint(const Eigen::AlignedBox3d& b) {
  return Eigen::AlignedBox2d(b.min().head<2>(), b.max().head<2>());
}

bool Overlaps(const Eigen::AlignedBox2d& a, const Eigen::AlignedBox2d& b, double margin) {
  return a.min().x() < b.max().x() + margin && b.min().x() < a.max().x() + margin &&
         a.min().y() < b.max().y() + margin && b.min().y() < a.max().y() + margin;
}

struct FurnitureRequest {
  std::string type;
  bool mandatory;
};

std::vector<FurnitureRequest> FurnitureFor(RoomType room, const HouseholdStats& stats, Rng& rng) {
  static const std::map<RoomType, std::vector<std::string>> kMandatory = {
      {RoomType::kKitchen, {"CounterTop", "Fridge", "Sink", "DiningTable"}},
      {RoomType::kLivingRoom, {"Sofa", "CoffeeTable", "TVStand"}},
      {RoomType::kBedroom, {"Bed", "Dresser"}},
      {RoomType::kBathroom, {"Toilet", "Sink", "TowelHolder"}},
  };
  std::vector<FurnitureRequest> out;
  const auto& mandatory = kMandatory.at(room);
  for (const auto& t : mandatory) out.push_back({t, true});
  for (const auto& [type, contents] : stats.receptacle_contents()) {
    (void)contents;
    const TypeInfo* info = stats.Find(type);
    if (!info || info->pickupable || info->assets.empty()) continue;
    if (std::find(mandatory.begin(), mandatory.end(), type) != mandatory.end()) continue;
    int affinity = info->room_affinity[static_cast<int>(room)];
    if (type == "Sink") affinity = (room == RoomType::kKitchen || room == RoomType::kBathroom) ? 2 : 0;  // annotated 0 everywhere
    if (affinity <= 0) continue;
    const double p = affinity >= 2 ? 0.7 : 0.3;
    if (!rng.Bernoulli(p)) continue;
    int count = 1;
    if (info->multiple_per_room) count += rng.Bernoulli(0.5) + rng.Bernoulli(0.25);
    for (int k = 0; k < count; ++k) out.push_back({type, false});
  }
  return out;
}

}  // namespace

Home GenerateHome(uint64_t seed, const HomeOptions& options, const HouseholdStats& stats) {
  Rng rng(seed);
  Home home;
  home.seed = seed;
  home.id = "home_" + std::to_string(seed);

  // --- floor plan
  const int n = rng.Int(options.min_rooms, options.max_rooms);
  double area = 0;
  for (int i = 0; i < n; ++i) area += rng.Uniform(14.0, 24.0);
  const double aspect = rng.Uniform(1.0, 1.6);
  const double width = std::sqrt(area * aspect), height = area / width;
  auto parts = SplitFloorPlan(rng, n, width, height);
  home.bounds = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(width, height));

  std::vector<int> by_area(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) by_area[i] = static_cast<int>(i);
  std::stable_sort(by_area.begin(), by_area.end(), [&](int a, int b) { return parts[a].volume() > parts[b].volume(); });
  const int rooms_n = static_cast<int>(parts.size());
  const int bathrooms = rooms_n >= 4 ? 1 + (rooms_n >= 7) : 0;
  std::vector<RoomType> types(rooms_n, RoomType::kBedroom);
  types[by_area[0]] = RoomType::kLivingRoom;
  types[by_area[1]] = RoomType::kKitchen;
  for (int k = 0; k < bathrooms; ++k) types[by_area[rooms_n - 1 - k]] = RoomType::kBathroom;
  int counters[kRoomTypeCount] = {0, 0, 0, 0};
  for (int i = 0; i < rooms_n; ++i) {
    const int t = static_cast<int>(types[i]);
    home.rooms.push_back({std::string(RoomTypeName(types[i])) + "_" + std::to_string(++counters[t]), types[i], parts[i]});
  }

  // --- doors: a spanning tree over shared walls (from the living room), plus maybe a loop
  const int living = by_area[0];
  std::vector<Adjacency> adj = FindAdjacencies(home.rooms, kDoorWidth + 0.4);
  std::vector<bool> connected(rooms_n, false);
  connected[living] = true;
  std::vector<bool> used(adj.size(), false);
  auto add_door = [&](size_t e) {
    const auto& a = adj[e];
    used[e] = true;
    const double u = rng.Uniform(a.lo + kDoorWidth / 2 + 0.1, a.hi - kDoorWidth / 2 - 0.1);
    const Eigen::Vector2d c = a.wall_along_x ? Eigen::Vector2d(u, a.line) : Eigen::Vector2d(a.line, u);
    home.doors.push_back({"door_" + std::to_string(home.doors.size() + 1), a.a, a.b, c, a.wall_along_x, kDoorWidth});
  };
  for (;;) {
    std::vector<size_t> candidates;
    std::vector<double> weights;
    for (size_t e = 0; e < adj.size(); ++e) {
      if (connected[adj[e].a] != connected[adj[e].b]) {
        candidates.push_back(e);
        weights.push_back((adj[e].a == living || adj[e].b == living) ? 3.0 : 1.0);
      }
    }
    if (candidates.empty()) break;
    double total = 0;
    for (double w : weights) total += w;
    double pick = rng.Uniform(0, total);
    size_t chosen = candidates.back();
    for (size_t k = 0; k < candidates.size(); ++k) {
      if ((pick -= weights[k]) < 0) {
        chosen = candidates[k];
        break;
      }
    }
    add_door(chosen);
    connected[adj[chosen].a] = connected[adj[chosen].b] = true;
  }
  if (rng.Bernoulli(0.3)) {
    std::vector<size_t> spare;
    for (size_t e = 0; e < adj.size(); ++e) {
      if (!used[e]) spare.push_back(e);
    }
    if (!spare.empty()) add_door(spare[rng.Index(spare.size())]);
  }
  // Rooms with no wall long enough for a door (rare) are dropped, keeping the home connected.
  for (int r = rooms_n - 1; r >= 0; --r) {
    if (connected[r]) continue;
    home.rooms.erase(home.rooms.begin() + r);
    for (auto& d : home.doors) {
      if (d.room_a > r) --d.room_a;
      if (d.room_b > r) --d.room_b;
    }
  }

  // --- walls: every room edge, cut at doors
  for (const auto& room : home.rooms) {
    const auto& b = room.box;
    struct Edge {
      bool along_x;
      double line, lo, hi;
    };
    const Edge edges[4] = {{true, b.min().y(), b.min().x(), b.max().x()}, {true, b.max().y(), b.min().x(), b.max().x()},
                           {false, b.min().x(), b.min().y(), b.max().y()}, {false, b.max().x(), b.min().y(), b.max().y()}};
    for (const auto& e : edges) {
      std::vector<std::pair<double, double>> gaps;
      for (const auto& d : home.doors) {
        const double dl = e.along_x ? d.center.y() : d.center.x();
        const double du = e.along_x ? d.center.x() : d.center.y();
        if (d.wall_along_x == e.along_x && std::abs(dl - e.line) < 1e-6 && du > e.lo && du < e.hi) {
          gaps.emplace_back(du - d.width / 2, du + d.width / 2);
        }
      }
      std::sort(gaps.begin(), gaps.end());
      double start = e.lo - kWallThickness / 2;
      auto emit = [&](double lo, double hi) {
        if (hi - lo < 1e-3) return;
        Eigen::Vector3d mn, mx;
        if (e.along_x) {
          mn = {lo, e.line - kWallThickness / 2, 0};
          mx = {hi, e.line + kWallThickness / 2, home.wall_height};
        } else {
          mn = {e.line - kWallThickness / 2, lo, 0};
          mx = {e.line + kWallThickness / 2, hi, home.wall_height};
        }
        home.walls.push_back({Eigen::AlignedBox3d(mn, mx)});
      };
      for (const auto& g : gaps) {
        emit(start, g.first);
        start = g.second;
      }
      emit(start, e.hi + kWallThickness / 2);
    }
  }

  // --- furniture
  for (size_t r = 0; r < home.rooms.size(); ++r) {
    const auto& room = home.rooms[r];
    const Eigen::AlignedBox2d inner(room.box.min() + Eigen::Vector2d::Constant(kWallThickness / 2 + 0.02),
                                    room.box.max() - Eigen::Vector2d::Constant(kWallThickness / 2 + 0.02));
    const double min_side = inner.sizes().minCoeff();
    std::vector<Eigen::AlignedBox2d> taken;
    for (const auto& d : home.doors) {
      if (d.room_a != static_cast<int>(r) && d.room_b != static_cast<int>(r)) continue;
      // Keep the doorway and a landing on each side clear.
      const Eigen::Vector2d half = d.wall_along_x ? Eigen::Vector2d(d.width / 2 + 0.1, 0.9) : Eigen::Vector2d(0.9, d.width / 2 + 0.1);
      taken.emplace_back(d.center - half, d.center + half);
    }
    int counter_index = -1;
    for (const auto& req : FurnitureFor(room.type, stats, rng)) {
      const TypeInfo* info = stats.Find(req.type);
      if (!info || info->assets.empty()) continue;
      const auto& asset = info->assets[rng.Index(info->assets.size())];
      double sx = asset.size.x(), sy = asset.size.y(), sz = asset.size.z();
      if (req.type == "CounterTop") {  // THOR counters are L-shaped corner pieces; use a straight run
        sx = std::min(sx, 0.6 * inner.sizes().maxCoeff());
        sy = 0.65;
      }
      const double cap = 0.45 * min_side;
      if (std::max(sx, sy) > cap) {
        const double s = cap / std::max(sx, sy);
        sx *= s;
        sy *= s;
      }
      Furniture f;
      f.type = req.type;
      f.room = static_cast<int>(r);
      f.kind = kContainers.count(req.type) ? ReceptacleKind::kContainer : ReceptacleKind::kSurface;
      f.openable = f.kind == ReceptacleKind::kContainer;
      f.mounted = kWallMounted.count(req.type) > 0;
      bool placed = false;
      if (req.type == "CoffeeMachine") {
        if (counter_index < 0) continue;  // it stands on a counter
        const auto top = Footprint(home.furniture[counter_index].box);
        if (top.sizes().minCoeff() < std::max(sx, sy) + 0.05) continue;
        const Eigen::Vector2d c(rng.Uniform(top.min().x() + sx / 2, top.max().x() - sx / 2),
                                rng.Uniform(top.min().y() + sy / 2, top.max().y() - sy / 2));
        const double z0 = home.furniture[counter_index].box.max().z();
        f.box = Eigen::AlignedBox3d(Eigen::Vector3d(c.x() - sx / 2, c.y() - sy / 2, z0),
                                    Eigen::Vector3d(c.x() + sx / 2, c.y() + sy / 2, z0 + sz));
        f.yaw = 0;
        placed = true;
      }
      for (int attempt = 0; attempt < 80 && !placed; ++attempt) {
        double ex, ey, yaw;
        Eigen::Vector2d c;
        if (kWallMounted.count(req.type) || rng.Bernoulli(0.75)) {
          const int side = rng.Int(0, 3);  // 0 south wall, 1 north, 2 west, 3 east
          const bool along_x = side < 2;
          ex = along_x ? sx : sy;
          ey = along_x ? sy : sx;
          if ((along_x ? inner.sizes().x() : inner.sizes().y()) < (along_x ? ex : ey) + 0.1) continue;
          if (along_x) {
            c.x() = rng.Uniform(inner.min().x() + ex / 2, inner.max().x() - ex / 2);
            c.y() = side == 0 ? inner.min().y() + ey / 2 : inner.max().y() - ey / 2;
            yaw = side == 0 ? M_PI / 2 : -M_PI / 2;
          } else {
            c.y() = rng.Uniform(inner.min().y() + ey / 2, inner.max().y() - ey / 2);
            c.x() = side == 2 ? inner.min().x() + ex / 2 : inner.max().x() - ex / 2;
            yaw = side == 2 ? 0.0 : M_PI;
          }
        } else {
          const bool rotate = rng.Bernoulli(0.5);
          ex = rotate ? sy : sx;
          ey = rotate ? sx : sy;
          const double m = 0.8;
          if (inner.sizes().x() < ex + 2 * m || inner.sizes().y() < ey + 2 * m) continue;
          c = {rng.Uniform(inner.min().x() + m + ex / 2, inner.max().x() - m - ex / 2),
               rng.Uniform(inner.min().y() + m + ey / 2, inner.max().y() - m - ey / 2)};
          yaw = rotate ? M_PI / 2 : 0.0;
        }
        const Eigen::AlignedBox2d fp(c - Eigen::Vector2d(ex / 2, ey / 2), c + Eigen::Vector2d(ex / 2, ey / 2));
        // 0.6 m between pieces keeps a passage for the robot (0.5 m wide) everywhere, so no
        // placement can cut a room in two.
        bool clash = false;
        for (const auto& t : taken) clash = clash || Overlaps(fp, t, kWallMounted.count(req.type) ? 0.05 : 0.6);
        if (clash) continue;
        const double z0 = kWallMounted.count(req.type) ? 0.8 : 0.0;
        f.box = Eigen::AlignedBox3d(Eigen::Vector3d(fp.min().x(), fp.min().y(), z0),
                                    Eigen::Vector3d(fp.max().x(), fp.max().y(), z0 + sz));
        f.yaw = yaw;
        taken.push_back(fp);
        placed = true;
      }
      if (!placed) continue;
      if (req.type == "CounterTop" && counter_index < 0) counter_index = static_cast<int>(home.furniture.size());
      home.furniture.push_back(f);
    }
  }

  // --- grid, start, and reachability: a receptacle the robot cannot get next to is removed
  const Eigen::Vector2d origin(-0.3, -0.3);
  const int gw = static_cast<int>(std::ceil((width + 0.6) / options.resolution));
  const int gh = static_cast<int>(std::ceil((height + 0.6) / options.resolution));
  auto build_grid = [&] {
    OccupancyGrid g(origin, options.resolution, gw, gh);
    // Outside the footprint is not floor.
    for (int i = 0; i < gh; ++i) {
      for (int j = 0; j < gw; ++j) g.Set(i, j, !home.bounds.contains(g.CenterOf(i, j)));
    }
    for (const auto& w : home.walls) g.FillBox(Eigen::AlignedBox2d(w.box.min().head<2>(), w.box.max().head<2>()), true);
    for (const auto& f : home.furniture) {
      if (f.box.min().z() < 0.5) g.FillBox(Footprint(f.box), true);  // wall-mounted and on-counter pieces leave the floor free
    }
    return g;
  };
  const double approach = options.robot_radius + 0.45;
  for (int pass = 0; pass < 3; ++pass) {
    home.grid = build_grid();
    const OccupancyGrid nav = home.grid.Inflated(options.robot_radius);
    // Start in the largest free region (furniture can wall off pockets), nearest the living
    // room's centre.
    std::vector<int> label(static_cast<size_t>(gw) * gh, -1);
    std::vector<int> sizes;
    for (int idx0 = 0; idx0 < gw * gh; ++idx0) {
      if (label[idx0] >= 0 || nav.Occupied(idx0 / gw, idx0 % gw)) continue;
      const int id = static_cast<int>(sizes.size());
      sizes.push_back(0);
      std::vector<int> stack{idx0};
      label[idx0] = id;
      while (!stack.empty()) {
        const int idx = stack.back();
        stack.pop_back();
        ++sizes[id];
        const int i = idx / gw, j = idx % gw;
        const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& q : nb) {
          if (nav.Occupied(q[0], q[1]) || label[q[0] * gw + q[1]] >= 0) continue;
          label[q[0] * gw + q[1]] = id;
          stack.push_back(q[0] * gw + q[1]);
        }
      }
    }
    const int main_region = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    const auto& lr = home.rooms[static_cast<size_t>(std::max(0, home.RoomAt(parts[living].center())))];
    double best = 1e18;
    home.start = lr.box.center();
    for (int i = 0; i < gh; ++i) {
      for (int j = 0; j < gw; ++j) {
        if (label[i * gw + j] != main_region) continue;
        const auto p = nav.CenterOf(i, j);
        const double d = (p - lr.box.center()).squaredNorm() + (lr.box.contains(p) ? 0.0 : 1e6);
        if (d < best) {
          best = d;
          home.start = p;
        }
      }
    }
    DistanceField field(nav, home.start);
    std::vector<Furniture> kept;
    for (const auto& f : home.furniture) {
      const auto fp = Footprint(f.box);
      const auto lo = nav.CellOf(fp.min() - Eigen::Vector2d::Constant(approach));
      const auto hi = nav.CellOf(fp.max() + Eigen::Vector2d::Constant(approach));
      bool reachable = false;
      for (int i = lo.x(); i <= hi.x() && !reachable; ++i) {
        for (int j = lo.y(); j <= hi.y() && !reachable; ++j) {
          reachable = std::isfinite(field.At(i, j)) && PointBoxDistance(nav.CenterOf(i, j), fp) <= approach;
        }
      }
      if (reachable) kept.push_back(f);
    }
    const bool changed = kept.size() != home.furniture.size();
    home.furniture = std::move(kept);
    if (!changed) break;
  }
  // Ids after the cull, numbered per type in placement order.
  std::map<std::string, int> per_type;
  for (auto& f : home.furniture) f.id = SnakeCase(f.type) + "_" + std::to_string(++per_type[f.type]);
  home.initially_open.assign(home.furniture.size(), false);

  // --- objects, from the receptacle tables with a per-home perturbation
  std::map<std::pair<std::string, std::string>, double> multiplier;
  per_type.clear();
  for (size_t fi = 0; fi < home.furniture.size(); ++fi) {
    const auto& f = home.furniture[fi];
    auto it = stats.receptacle_contents().find(f.type);
    if (it == stats.receptacle_contents().end()) continue;
    const auto fp = Footprint(f.box);
    const int capacity = f.kind == ReceptacleKind::kContainer ? 6 : std::max(1, static_cast<int>(fp.volume() / 0.06));
    std::vector<Eigen::AlignedBox2d> occupied;
    for (const auto& [otype, p] : it->second) {
      const TypeInfo* info = stats.Find(otype);
      if (!info || !info->pickupable || info->assets.empty()) continue;
      auto key = std::make_pair(f.type, otype);
      auto m = multiplier.find(key);
      if (m == multiplier.end()) m = multiplier.emplace(key, std::exp(options.perturbation * rng.Normal())).first;
      const double pp = std::min(0.95, p * m->second);
      home.placement_p[key] = pp;
      if (!rng.Bernoulli(pp) || static_cast<int>(occupied.size()) >= capacity) continue;
      const auto& asset = info->assets[rng.Index(info->assets.size())];
      const Eigen::Vector3d size = asset.size;
      const double margin = f.kind == ReceptacleKind::kContainer ? 0.08 : 0.01;
      if (!f.mounted && (size.x() + 2 * margin > fp.sizes().x() || size.y() + 2 * margin > fp.sizes().y())) continue;
      if (f.kind == ReceptacleKind::kContainer && size.z() + 0.2 > f.box.sizes().z()) continue;
      bool placed = false;
      Placement pl;
      pl.furniture = static_cast<int>(fi);
      pl.relation = f.kind == ReceptacleKind::kContainer ? Relation::kIn : Relation::kOn;
      for (int attempt = 0; attempt < 12 && !placed; ++attempt) {
        // Things hang from a mounted holder, centred on it.
        const Eigen::Vector2d c =
            f.mounted ? Eigen::Vector2d(fp.center())
                      : Eigen::Vector2d(rng.Uniform(fp.min().x() + margin + size.x() / 2, fp.max().x() - margin - size.x() / 2),
                                        rng.Uniform(fp.min().y() + margin + size.y() / 2, fp.max().y() - margin - size.y() / 2));
        const Eigen::AlignedBox2d ob(c - size.head<2>() / 2, c + size.head<2>() / 2);
        bool clash = false;
        for (const auto& o : occupied) clash = clash || (f.kind == ReceptacleKind::kSurface && !f.mounted && Overlaps(ob, o, 0.01));
        if (clash) continue;
        const double z = f.kind == ReceptacleKind::kContainer
                             ? rng.Uniform(f.box.min().z() + 0.1 + size.z() / 2, f.box.max().z() - 0.1 - size.z() / 2)
                             : f.box.max().z() + size.z() / 2;
        pl.position = Eigen::Vector3d(c.x(), c.y(), z);
        occupied.push_back(ob);
        placed = true;
      }
      if (!placed) continue;
      home.objects.push_back({SnakeCase(otype) + "_" + std::to_string(++per_type[otype]), otype, size});
      home.initial.push_back(pl);
    }
  }
  return home;
}

}  // namespace mnemo::world
