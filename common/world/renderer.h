#pragma once
// Egocentric RGB-D rendering of a home by rasterising boxes (walls, floors, furniture, objects)
// with a z-buffer: depth is axial (along the optical axis) in millimetres, 0 where invalid, plus
// an instance-id image. Noise models for depth and pose live beside it.
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "world/world.h"

namespace mnemo::world {

struct CameraModel {
  int width = 320;
  int height = 240;
  double fx = 262.5, fy = 262.5, cx = 160.0, cy = 120.0;
  double min_depth_m = 0.3;  ///< closer than this reads as invalid (0), as on a Kinect
  double max_depth_m = 8.0;  ///< farther than this reads as invalid
  /// Kinect-like intrinsics scaled to `width` x `height` (fx = 525 px at 640 wide).
  static CameraModel Kinect(int width, int height);
};

/// Instance ids in the instance image: 0 structure (walls, floors) or nothing; furniture f is
/// f + 1; object o is furniture_count + 1 + o.
struct InstanceIds {
  int furniture_count = 0;
  uint16_t Furniture(int f) const { return static_cast<uint16_t>(f + 1); }
  uint16_t Object(int o) const { return static_cast<uint16_t>(furniture_count + 1 + o); }
  int ObjectOf(uint16_t id) const { return id > furniture_count ? id - furniture_count - 1 : -1; }
  int FurnitureOf(uint16_t id) const { return id >= 1 && id <= furniture_count ? id - 1 : -1; }
};

struct RenderedFrame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;         ///< rgb8, row-major
  std::vector<uint16_t> depth_mm;   ///< axial depth, millimetres, 0 invalid
  std::vector<uint16_t> instance;   ///< see InstanceIds
};

/// How the rasteriser fills a triangle. Every kernel writes the same bits (a test holds them to
/// one another); kAuto picks the fastest this CPU runs.
enum class RasterKernel { kAuto, kPortable, kAvx2, kAvx512 };

class Renderer {
 public:
  Renderer(const Home& home, const CameraModel& camera, RasterKernel kernel = RasterKernel::kAuto);
  /// False when the kernel asked for cannot run on this CPU (the portable one runs instead).
  bool kernel_available() const { return kernel_available_; }
  /// Renders the world's current state from `world_T_camera` (optical frame) into `out`
  /// (buffers reused between calls).
  void Render(const World& world, const Eigen::Isometry3d& world_T_camera, RenderedFrame* out) const;
  const CameraModel& camera() const { return camera_; }
  const InstanceIds& ids() const { return ids_; }

 private:
  struct Face {
    Eigen::Vector3d v[4];
    Eigen::Vector3d normal;
  };
  void DrawBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& camera_T_world, const uint8_t color[3],
               uint16_t id, int skip_face, RenderedFrame* out, std::vector<float>* zbuf) const;
  void DrawPolygon(const Eigen::Vector3d* cam_pts, int n, const uint8_t color[3], uint16_t id, RenderedFrame* out,
                   std::vector<float>* zbuf) const;

  const Home* home_;  // borrowed; must outlive the renderer
  CameraModel camera_;
  InstanceIds ids_;
  bool avx2_ = false;
  bool avx512_ = false;  // eight rows at a time; implies avx2_ for the remaining rows
  bool kernel_available_ = true;
  mutable std::vector<float> zbuf_;
};

struct NoiseOptions {
  /// Axial depth noise sigma(z) = a + b * (z - 0.4 m)^2, in millimetres with z in metres
  /// (Kinect-like); a = b = 0 disables it.
  double depth_sigma_a_mm = 1.2;
  double depth_sigma_b_mm = 1.9;
};

/// Adds depth noise in place (invalid pixels stay 0): each valid pixel d becomes
/// `d + rng.Normal(0, sigma(d))` rounded to millimetres and clamped to [1, 65535], bit for bit,
/// whichever kernel runs (world/depth_noise.cc).
void ApplyDepthNoise(const NoiseOptions& options, Rng& rng, std::vector<uint16_t>* depth_mm);

namespace detail {
/// The kernels behind ApplyDepthNoise, for the tests that hold them to one another. kAuto picks
/// the fastest this CPU runs. Returns false, changing nothing, when `kernel` cannot run here.
enum class NoiseKernel { kAuto, kPortable, kAvx2, kAvx512 };
bool ApplyDepthNoiseWith(NoiseKernel kernel, const NoiseOptions& options, Rng& rng, std::vector<uint16_t>* depth_mm);
}  // namespace detail

}  // namespace mnemo::world
