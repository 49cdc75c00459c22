#include "world/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "world/simd.h"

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

// Where one row of a triangle starts: its barycentric weights at pixel x0 and their steps along x.
struct RowStart {
  double w0, w1, dw0, dw1;
};

RowStart RowOf(const double* u, const double* v, int a, int b, int c, double inv, int x0, int y) {
  // Pixel (x, y) samples the image point (x, y): integer pixel coordinates are pixel centres,
  // the convention unprojection uses (X = (u - cx) z / fx).
  const double py = y;
  const double px0 = x0;
  return {((u[b] - px0) * (v[c] - py) - (u[c] - px0) * (v[b] - py)) * inv,
          ((u[c] - px0) * (v[a] - py) - (u[a] - px0) * (v[c] - py)) * inv, -(v[c] - py - (v[b] - py)) * inv,
          -(v[a] - py - (v[c] - py)) * inv};
}

#ifdef MNEMO_WORLD_SIMD
// Column x of rows y..y+lanes-1: the lanes of `nearer` passed the depth test at depths z[lane].
inline void WriteLanes(int lanes, unsigned nearer, const float* z, int x, int y, int width, const uint8_t* color, uint16_t id,
                       float* zbuf, uint16_t* instance, uint8_t* rgb) {
  for (int l = 0; l < lanes; ++l) {
    if (!(nearer & (1u << l))) continue;
    const int idx = (y + l) * width + x;
    zbuf[idx] = z[l];
    instance[idx] = id;
    uint8_t* px = rgb + static_cast<size_t>(idx) * 3;
    px[0] = color[0];
    px[1] = color[1];
    px[2] = color[2];
  }
}

// Four rows y..y+3 of one triangle at once, a row per lane, bit for bit what the portable loop in
// DrawPolygon writes. Each lane steps its row's weights pixel by pixel exactly as that loop does
// (their roundings are part of the result), which a lane per pixel could not; and a triangle's
// pixels are distinct, so filling its rows side by side changes no outcome of a depth test.
MNEMO_AVX2 void FillFourRowsAvx2(const RowStart* rows, int x0, int x1, int y, int width,
                                                       const double* iz, const uint8_t* color, uint16_t id, float* zbuf,
                                                       uint16_t* instance, uint8_t* rgb) {
  __m256d w0 = _mm256_setr_pd(rows[0].w0, rows[1].w0, rows[2].w0, rows[3].w0);
  __m256d w1 = _mm256_setr_pd(rows[0].w1, rows[1].w1, rows[2].w1, rows[3].w1);
  const __m256d dw0 = _mm256_setr_pd(rows[0].dw0, rows[1].dw0, rows[2].dw0, rows[3].dw0);
  const __m256d dw1 = _mm256_setr_pd(rows[0].dw1, rows[1].dw1, rows[2].dw1, rows[3].dw1);
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d iza = _mm256_set1_pd(iz[0]), izb = _mm256_set1_pd(iz[1]), izc = _mm256_set1_pd(iz[2]);
  const __m128i rows_apart = _mm_setr_epi32(0, width, 2 * width, 3 * width);
  for (int x = x0; x <= x1; ++x, w0 = _mm256_add_pd(w0, dw0), w1 = _mm256_add_pd(w1, dw1)) {
    const __m256d w2 = _mm256_sub_pd(_mm256_sub_pd(one, w0), w1);
    // "not less than 0", as the portable loop's `w < 0` rejects: NaN weights count as inside.
    const __m256d inside = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(w0, zero, _CMP_NLT_UQ), _mm256_cmp_pd(w1, zero, _CMP_NLT_UQ)),
                                         _mm256_cmp_pd(w2, zero, _CMP_NLT_UQ));
    const int in = _mm256_movemask_pd(inside);
    if (in == 0) continue;
    const __m256d q = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(w0, iza), _mm256_mul_pd(w1, izb)), _mm256_mul_pd(w2, izc));
    const __m128 zv = _mm256_cvtpd_ps(_mm256_div_pd(one, q));
    const __m128i at = _mm_add_epi32(_mm_set1_epi32(y * width + x), rows_apart);
    // The depth test, `z >= zbuf` rejecting as in the portable loop.
    const int nearer = in & _mm_movemask_ps(_mm_cmp_ps(zv, _mm_i32gather_ps(zbuf, at, 4), _CMP_NGE_UQ));
    if (nearer == 0) continue;
    alignas(16) float z[4];
    _mm_store_ps(z, zv);
    WriteLanes(4, static_cast<unsigned>(nearer), z, x, y, width, color, id, zbuf, instance, rgb);
  }
}

// Eight rows y..y+7 at once, a row per lane, as FillFourRowsAvx2 (the same operations per lane, so
// the same bits): a frame's wide floor and wall triangles are scanned with half the passes.
// GCC 12's intrinsics fill unused lanes from _mm512_undefined_*(), a self-initialised variable
// that -Wmaybe-uninitialized reports at every use (a known false positive of the headers).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
MNEMO_AVX512 void FillEightRowsAvx512(const RowStart* rows, int x0, int x1, int y, int width, const double* iz,
                                      const uint8_t* color, uint16_t id, float* zbuf, uint16_t* instance, uint8_t* rgb) {
  alignas(64) double start0[8], start1[8], step0[8], step1[8];
  for (int l = 0; l < 8; ++l) {
    start0[l] = rows[l].w0;
    start1[l] = rows[l].w1;
    step0[l] = rows[l].dw0;
    step1[l] = rows[l].dw1;
  }
  __m512d w0 = _mm512_load_pd(start0), w1 = _mm512_load_pd(start1);
  const __m512d dw0 = _mm512_load_pd(step0), dw1 = _mm512_load_pd(step1);
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
  const __m512d iza = _mm512_set1_pd(iz[0]), izb = _mm512_set1_pd(iz[1]), izc = _mm512_set1_pd(iz[2]);
  const __m256i rows_apart = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(width));
  for (int x = x0; x <= x1; ++x, w0 = _mm512_add_pd(w0, dw0), w1 = _mm512_add_pd(w1, dw1)) {
    const __m512d w2 = _mm512_sub_pd(_mm512_sub_pd(one, w0), w1);
    // "not less than 0", as the portable loop's `w < 0` rejects: NaN weights count as inside.
    const __mmask8 in = _mm512_cmp_pd_mask(w0, zero, _CMP_NLT_UQ) & _mm512_cmp_pd_mask(w1, zero, _CMP_NLT_UQ) &
                        _mm512_cmp_pd_mask(w2, zero, _CMP_NLT_UQ);
    if (in == 0) continue;
    const __m512d q = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(w0, iza), _mm512_mul_pd(w1, izb)), _mm512_mul_pd(w2, izc));
    const __m256 zv = _mm512_cvtpd_ps(_mm512_div_pd(one, q));
    const __m256i at = _mm256_add_epi32(_mm256_set1_epi32(y * width + x), rows_apart);
    // The depth test, `z >= zbuf` rejecting as in the portable loop; only the lanes inside read.
    const __mmask8 nearer = in & _mm256_cmp_ps_mask(zv, _mm256_mmask_i32gather_ps(_mm256_setzero_ps(), in, at, zbuf, 4), _CMP_NGE_UQ);
    if (nearer == 0) continue;
    alignas(32) float z[8];
    _mm256_store_ps(z, zv);
    WriteLanes(8, static_cast<unsigned>(nearer), z, x, y, width, color, id, zbuf, instance, rgb);
  }
}
#pragma GCC diagnostic pop
#endif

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

Renderer::Renderer(const Home& home, const CameraModel& camera, RasterKernel kernel) : home_(&home), camera_(camera) {
  ids_.furniture_count = static_cast<int>(home.furniture.size());
#ifdef MNEMO_WORLD_SIMD
  const bool has_avx2 = simd::HasAvx2(), has_avx512 = simd::HasAvx512();
#else
  const bool has_avx2 = false, has_avx512 = false;
#endif
  avx2_ = kernel != RasterKernel::kPortable && has_avx2;
  avx512_ = (kernel == RasterKernel::kAuto || kernel == RasterKernel::kAvx512) && has_avx512;
  kernel_available_ = (kernel != RasterKernel::kAvx2 || has_avx2) && (kernel != RasterKernel::kAvx512 || has_avx512);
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
    int y = y0;
#ifdef MNEMO_WORLD_SIMD
    if (avx2_) {
      const double corner_iz[3] = {iz[a], iz[b], iz[c]};
      for (; avx512_ && y + 7 <= y1; y += 8) {
        RowStart rows[8];
        for (int l = 0; l < 8; ++l) rows[l] = RowOf(u, v, a, b, c, inv, x0, y + l);
        FillEightRowsAvx512(rows, x0, x1, y, w, corner_iz, color, id, zbuf->data(), out->instance.data(), out->rgb.data());
      }
      for (; y + 3 <= y1; y += 4) {
        const RowStart rows[4] = {RowOf(u, v, a, b, c, inv, x0, y), RowOf(u, v, a, b, c, inv, x0, y + 1),
                                  RowOf(u, v, a, b, c, inv, x0, y + 2), RowOf(u, v, a, b, c, inv, x0, y + 3)};
        FillFourRowsAvx2(rows, x0, x1, y, w, corner_iz, color, id, zbuf->data(), out->instance.data(), out->rgb.data());
      }
    }
#endif
    for (; y <= y1; ++y) {
      auto [w0, w1, dw0, dw1] = RowOf(u, v, a, b, c, inv, x0, y);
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
  out->depth_mm.resize(n);  // every pixel written below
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
  // Branch-free, so that it vectorises: millimetres inside the sensor's range, 0 (invalid) outside
  // it and where nothing was drawn (infinity).
  const double near = camera_.min_depth_m, far = camera_.max_depth_m;  // compared in double, as before
  const float* zb = zbuf_.data();
  uint16_t* depth = out->depth_mm.data();
  for (size_t i = 0; i < n; ++i) {
    const float z = zb[i];
    const bool in_range = z >= near && z <= far;
    const float mm = in_range ? z * 1000.0f + 0.5f : 0.0f;  // in [0.5, 65535] for any range up to 65 m
    depth[i] = static_cast<uint16_t>(static_cast<int32_t>(mm));
  }
}

}  // namespace mnemo::world
