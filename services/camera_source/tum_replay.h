#pragma once
// Replays a recorded RGB-D sequence in the TUM RGB-D layout: rgb.txt and depth.txt ("timestamp
// filename" lines, '#' comments), groundtruth.txt ("timestamp tx ty tz qx qy qz qw", metres,
// world_T_camera). Colour and depth are associated by nearest timestamp, and the pose by nearest
// ground-truth stamp, each within `max_dt_s`. An optional camera.json beside them gives the
// recording's intrinsics and depth units ({"fx", "fy", "cx", "cy", "depth_units_per_m"}): a TUM
// folder does not say which camera took it.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace mnemo::camera_source {

struct TumEntry {
  double stamp = 0;              ///< seconds, the colour image's
  std::string rgb_path;          ///< absolute
  std::string depth_path;        ///< absolute
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
};

/// The recording's camera, from its camera.json.
struct TumCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double depth_units_per_m = 0;
};

struct TumSequence {
  std::vector<TumEntry> entries;
  std::optional<TumCamera> camera;  ///< when the folder has a camera.json
};

/// Reads and associates the folder. False with `error` naming the file and line on a missing file,
/// a malformed line, a non-finite or non-unit pose, or no associable frame.
bool LoadTumSequence(const std::string& folder, double max_dt_s, TumSequence* out, std::string* error);

struct TumImages {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;       ///< rgb8
  std::vector<uint16_t> depth;    ///< raw PNG units (TUM: 5000 per metre)
};

/// Loads one entry's images (OpenCV). False with `error` naming the file when unreadable, of the
/// wrong kind (colour not 8-bit 3-channel, depth not 16-bit 1-channel), sizes differ, or larger
/// than 640x480.
bool LoadTumImages(const TumEntry& entry, TumImages* out, std::string* error);

}  // namespace mnemo::camera_source
