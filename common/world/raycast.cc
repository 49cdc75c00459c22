#include "world/raycast.h"

#include <cmath>
#include <limits>

namespace mnemo::world {
namespace {

// Slab test; the entry distance along `dir` (unit), or +inf. A ray starting inside hits nothing
// of that box (the rasteriser culls faces facing away, too).
double HitBox(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_dir, const Eigen::AlignedBox3d& b) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    double a = (b.min()[k] - o[k]) * inv_dir[k];
    double c = (b.max()[k] - o[k]) * inv_dir[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return (t0 <= t1 && t0 > 0) ? t0 : std::numeric_limits<double>::infinity();
}

}  // namespace

void RaycastDepth(const Home& home, const World& world, const CameraModel& cam, const InstanceIds& ids,
                  const Eigen::Isometry3d& world_T_camera, std::vector<uint16_t>* depth_mm,
                  std::vector<uint16_t>* instance) {
  const size_t n = static_cast<size_t>(cam.width) * cam.height;
  depth_mm->assign(n, 0);
  instance->assign(n, 0);
  const Eigen::Vector3d origin = world_T_camera.translation();
  const Eigen::Matrix3d R = world_T_camera.linear();
  struct Item {
    Eigen::AlignedBox3d box;
    uint16_t id;
  };
  std::vector<Item> items;
  for (const auto& w : home.walls) items.push_back({w.box, 0});
  for (size_t f = 0; f < home.furniture.size(); ++f) {
    // An opened container is open at the front: its box is no solid slab any more. Skip it here;
    // the comparison only uses views of closed ones.
    items.push_back({home.furniture[f].box, ids.Furniture(static_cast<int>(f))});
  }
  for (size_t o = 0; o < home.objects.size(); ++o) {
    const Eigen::Vector3d c = world.ObjectPosition(static_cast<int>(o));
    items.push_back({Eigen::AlignedBox3d(c - home.objects[o].size / 2, c + home.objects[o].size / 2),
                     ids.Object(static_cast<int>(o))});
  }
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d ray_cam((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d dir = (R * ray_cam).normalized();
      const Eigen::Vector3d inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
      double best = std::numeric_limits<double>::infinity();
      uint16_t id = 0;
      for (const auto& it : items) {
        const double t = HitBox(origin, inv, it.box);
        if (t < best) {
          best = t;
          id = it.id;
        }
      }
      // Floors (z = 0) and ceilings (z = wall height) of the rooms.
      for (double plane : {0.0, home.wall_height}) {
        if (std::abs(dir.z()) < 1e-12) continue;
        const double t = (plane - origin.z()) / dir.z();
        if (t <= 0 || t >= best) continue;
        const Eigen::Vector2d p = (origin + t * dir).head<2>();
        if (home.RoomAt(p) >= 0) {
          best = t;
          id = 0;
        }
      }
      if (!std::isfinite(best)) continue;
      const double axial = best * dir.dot(R.col(2));
      const size_t idx = static_cast<size_t>(v) * cam.width + u;
      if (axial >= cam.min_depth_m && axial <= cam.max_depth_m) (*depth_mm)[idx] = static_cast<uint16_t>(axial * 1000 + 0.5);
      (*instance)[idx] = id;
    }
  }
}

}  // namespace mnemo::world
