#include "world/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mnemo::world {
namespace {

constexpr double kNear = 0.05;  // metres; geometry closer is clipped away

void ColorOf(const std::string& key, uint8_t out[3]) {
  // FNV-1a of the type: the same type always gets the same, fairly saturated colour.
  uint32_t h = 2166136261u;
  for (char c : key) h = (h ^ static_cast<uint8_t>(c)) * 16777619u;
  out[0] = static_cast<uint8_t>(60 + (h & 0xff) % 180);
  out[1] = static_cast<uint8_t>(60 + ((h >> 8) & 0xff) % 180);
  out[2] = static_cast<uint8_t>(60 + ((h >> 16) & 0xff) % 180);
}

}  // namespace

CameraModel CameraModel::Kinect(int width, int height) {
  CameraModel c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 525.0 * width / 640.0;
  c.cx = width / 2.0 - 0.5;
  c.cy = height / 2.0 - 0.5;
  return c;
}

Renderer::Renderer(const Home& home, const CameraModel& camera) : home_(&home), camera_(camera) {
  ids_.furniture_count = static_cast<int>(home.furniture.size());
}

void Renderer::DrawPolygon(const Eigen::Vector3d* in, int n, const uint8_t color[3], uint16_t id, RenderedFrame* out,
                           std::vector<float>* zbuf) const {
  // Sutherland-Hodgman against the near plane z = kNear (camera frame).
  Eigen::Vector3d clipped[8];
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& a = in[k];
    const Eigen::Vector3d& b = in[(k + 1) % n];
    const bool ia = a.z() >= kNear, ib = b.z() >= kNear;
    if (ia) clipped[m++] = a;
    if (ia != ib) clipped[m++] = a + (b - a) * ((kNear - a.z()) / (b.z() - a.z()));
  }
  if (m < 3) return;
  double u[8], v[8], iz[8];
  for (int k = 0; k < m; ++k) {
    iz[k] = 1.0 / clipped[k].z();
    u[k] = camera_.fx * clipped[k].x() * iz[k] + camera_.cx;
    v[k] = camera_.fy * clipped[k].y() * iz[k] + camera_.cy;
  }
  const int w = out->width, h = out->height;
  for (int t = 1; t + 1 < m; ++t) {  // fan
    const int a = 0, b = t, c = t + 1;
    const double area = (u[b] - u[a]) * (v[c] - v[a]) - (u[c] - u[a]) * (v[b] - v[a]);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({u[a], u[b], u[c]}))));
    const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({u[a], u[b], u[c]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({v[a], v[b], v[c]}))));
    const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({v[a], v[b], v[c]}))));
    if (x0 > x1 || y0 > y1) continue;
    const double inv = 1.0 / area;
    // Barycentric weights are affine in (x, y): step them incrementally along a row.
    for (int y = y0; y <= y1; ++y) {
      // Pixel (x, y) samples the image point (x, y): integer pixel coordinates are pixel centres,
      // the convention unprojection uses (X = (u - cx) z / fx).
      const double py = y;
      const double px0 = x0;
      double w0 = ((u[b] - px0) * (v[c] - py) - (u[c] - px0) * (v[b] - py)) * inv;
      double w1 = ((u[c] - px0) * (v[a] - py) - (u[a] - px0) * (v[c] - py)) * inv;
      const double dw0 = -(v[c] - py - (v[b] - py)) * inv;
      const double dw1 = -(v[a] - py - (v[c] - py)) * inv;
      for (int x = x0; x <= x1; ++x, w0 += dw0, w1 += dw1) {
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // 1/z is affine in screen space, so this is the perspective-correct depth.
        const float z = static_cast<float>(1.0 / (w0 * iz[a] + w1 * iz[b] + w2 * iz[c]));
        const int idx = y * w + x;
        if (z >= (*zbuf)[idx]) continue;
        (*zbuf)[idx] = z;
        out->instance[idx] = id;
        uint8_t* px = &out->rgb[static_cast<size_t>(idx) * 3];
        px[0] = color[0];
        px[1] = color[1];
        px[2] = color[2];
      }
    }
  }
}

void Renderer::DrawBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& camera_T_world, const uint8_t color[3],
                       uint16_t id, int skip_face, RenderedFrame* out, std::vector<float>* zbuf) const {
  const Eigen::Vector3d& lo = box.min();
  const Eigen::Vector3d& hi = box.max();
  Eigen::Vector3d corners[8];
  int behind = 0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d p((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
    corners[k] = camera_T_world * p;
    behind += corners[k].z() < kNear;
  }
  if (behind == 8) return;
  // Faces: -x, +x, -y, +y, -z, +z with corner indices, normals in world frame.
  static const int kFaces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  static const Eigen::Vector3d kNormals[6] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
  const Eigen::Vector3d cam_pos = camera_T_world.inverse().translation();
  const bool open = skip_face >= 0;
  for (int f = 0; f < 6; ++f) {
    if (f == skip_face) continue;
    // Back faces are hidden by the box's other faces, except inside an opened container.
    const Eigen::Vector3d face_point = (f % 2 == 0) ? lo : hi;
    const double facing = kNormals[f].dot(cam_pos - face_point);
    if (!open && facing <= 0) continue;
    // Flat shading from a fixed light: top brightest, sides by direction.
    static const double kShade[6] = {0.78, 0.70, 0.86, 0.64, 0.45, 1.0};
    const double s = open && facing <= 0 ? 0.5 * kShade[f] : kShade[f];
    const uint8_t shaded[3] = {static_cast<uint8_t>(color[0] * s), static_cast<uint8_t>(color[1] * s),
                               static_cast<uint8_t>(color[2] * s)};
    Eigen::Vector3d pts[4];
    for (int k = 0; k < 4; ++k) pts[k] = corners[kFaces[f][k]];
    DrawPolygon(pts, 4, shaded, id, out, zbuf);
  }
}

void Renderer::Render(const World& world, const Eigen::Isometry3d& world_T_camera, RenderedFrame* out) const {
  const int w = camera_.width, h = camera_.height;
  const size_t n = static_cast<size_t>(w) * h;
  out->width = w;
  out->height = h;
  out->rgb.assign(n * 3, 0);
  out->depth_mm.assign(n, 0);
  out->instance.assign(n, 0);
  zbuf_.assign(n, std::numeric_limits<float>::infinity());
  const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
  const Eigen::Vector2d cam_xy = world_T_camera.translation().head<2>();
  const double cull = camera_.max_depth_m + 2.0;

  const uint8_t floor_color[3] = {150, 140, 120};
  const uint8_t wall_color[3] = {205, 205, 200};
  const uint8_t ceiling_color[3] = {235, 235, 235};
  for (const auto& room : home_->rooms) {
    Eigen::Vector3d floor[4] = {{room.box.min().x(), room.box.min().y(), 0}, {room.box.max().x(), room.box.min().y(), 0},
                                {room.box.max().x(), room.box.max().y(), 0}, {room.box.min().x(), room.box.max().y(), 0}};
    Eigen::Vector3d ceil[4];
    for (int k = 0; k < 4; ++k) {
      ceil[k] = camera_T_world * (floor[k] + Eigen::Vector3d(0, 0, home_->wall_height));
      floor[k] = camera_T_world * floor[k];
    }
    DrawPolygon(floor, 4, floor_color, 0, out, &zbuf_);
    DrawPolygon(ceil, 4, ceiling_color, 0, out, &zbuf_);
  }
  for (const auto& wall : home_->walls) {
    const Eigen::AlignedBox2d fp(wall.box.min().head<2>(), wall.box.max().head<2>());
    if ((fp.min() - cam_xy).cwiseMax(cam_xy - fp.max()).cwiseMax(0.0).norm() > cull) continue;
    DrawBox(wall.box, camera_T_world, wall_color, 0, -1, out, &zbuf_);
  }
  const auto& state = world.state();
  for (size_t f = 0; f < home_->furniture.size(); ++f) {
    const auto& furn = home_->furniture[f];
    if ((furn.box.center().head<2>() - cam_xy).norm() > cull) continue;
    uint8_t color[3];
    ColorOf(furn.type, color);
    int skip = -1;
    if (furn.kind == ReceptacleKind::kContainer && state.open[f]) {
      // The opened door is the face the front looks through (yaw 0 -> +x face).
      const double c = std::cos(furn.yaw), s = std::sin(furn.yaw);
      skip = std::abs(c) > std::abs(s) ? (c > 0 ? 1 : 0) : (s > 0 ? 3 : 2);
    }
    DrawBox(furn.box, camera_T_world, color, ids_.Furniture(static_cast<int>(f)), skip, out, &zbuf_);
  }
  for (size_t o = 0; o < home_->objects.size(); ++o) {
    const Eigen::Vector3d c = world.ObjectPosition(static_cast<int>(o));
    if ((c.head<2>() - cam_xy).norm() > cull) continue;
    const Eigen::Vector3d half = home_->objects[o].size / 2;
    uint8_t color[3];
    ColorOf(home_->objects[o].type, color);
    DrawBox(Eigen::AlignedBox3d(c - half, c + half), camera_T_world, color, ids_.Object(static_cast<int>(o)), -1, out,
            &zbuf_);
  }
  for (size_t i = 0; i < n; ++i) {
    const float z = zbuf_[i];
    if (z >= camera_.min_depth_m && z <= camera_.max_depth_m) out->depth_mm[i] = static_cast<uint16_t>(z * 1000.0f + 0.5f);
  }
}

namespace {

// One pixel's noisy depth, bit for bit what `d + rng.Normal(0.0, sigma)` rounded to millimetres
// gives, from the same two draws, faster. std::cos was the simulator's largest cost (a quarter of
// `mnemo bench memory`'s CPU, measured with perf). cosf is several times cheaper and within
// |arg - float(arg)| + 1 float ulp < 5e-7 of cos(arg) (glibc's cosf: < 0.6 ulp). The result is an
// integer, so the float cosine decides it whenever the noisy depth is farther than twice that
// error (times the scale, plus 1e-6 mm of slack for rounding) from a rounding boundary or the clamp;
// otherwise the double cosine decides, as Rng::Normal computes it: an estimated few pixels in
// 10^5 (twice the margin over each millimetre: 2e-5-4e-5 at 1-3 m, not counted at run time).
uint16_t NoisyDepth(uint16_t d, double sigma, Rng& rng) {
  const double u1 = 1.0 - rng.Uniform();  // Rng::Normal's draws, in its order
  const double u2 = rng.Uniform();
  const double scale = sigma * std::sqrt(-2.0 * std::log(u1));
  const double arg = 6.283185307179586 * u2;
  const double fast = d + scale * static_cast<double>(std::cos(static_cast<float>(arg)));
  const double margin = std::abs(scale) * 1e-6 + 1e-6;
  const double lo = fast - margin + 0.5, hi = fast + margin + 0.5;
  if (lo >= 1.5 && hi <= 65535.0 && std::floor(lo) == std::floor(hi)) return static_cast<uint16_t>(lo);
  const double noisy = d + (0.0 + scale * std::cos(arg));
  return static_cast<uint16_t>(std::clamp(noisy, 1.0, 65535.0) + 0.5);
}

}  // namespace

void ApplyDepthNoise(const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
  if (o.depth_sigma_a_mm <= 0 && o.depth_sigma_b_mm <= 0) return;
  for (auto& d : *depth_mm) {
    if (d == 0) continue;
    const double z = d * 0.001;
    const double sigma = o.depth_sigma_a_mm + o.depth_sigma_b_mm * (z - 0.4) * (z - 0.4);
    d = NoisyDepth(d, sigma, rng);
  }
}

}  // namespace mnemo::world
