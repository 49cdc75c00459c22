#pragma once
// The memory on a recording: a TUM RGB-D folder played by camera_source (REPLAY), a real detector
// (services/detector) on its colour images, and the memory building entities from the detections,
// as three processes over DDS, the way they run on a robot. `mnemo run --mode replay` and
// `mnemo bench perception` both run it.
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace mnemo::tools {

struct ReplayOptions {
  std::string sequence;             ///< the TUM folder (rgb.txt, depth.txt, groundtruth.txt, camera.json)
  int domain = -1;                  ///< -1: lease a free one
  std::string robot_id = "robot_0";
  /// false: the camera waits for the memory (every frame applied, the same run every time);
  /// true: the recording's own pace, the detector and memory keeping up as they can.
  bool realtime = false;
  std::string log_level = "warn";
  bool echo_services = true;
  std::map<std::string, std::string> service_configs;  ///< --config SERVICE=FILE
  std::vector<std::string> service_overrides;          ///< --set SERVICE.field=value
  std::chrono::seconds timeout{900};
};

/// What the memory made of the recording.
struct ReplayEntity {
  uint32_t id = 0;
  std::string name, category;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  ///< world, metres, at the end
  uint32_t observations = 0;
  float confidence = 0;
  /// The entity's centroid after each frame that saw it (its observations grew), in order.
  std::vector<Eigen::Vector3d> history;
};

/// One detection as the detector published it (mnemo/perception/detections).
struct ReplayDetection {
  std::string label;
  float score = 0;
  int u_min = 0, v_min = 0, u_max = 0, v_max = 0;
  std::vector<uint32_t> mask_rle;  ///< core/mask_runs.h; empty: the whole box
};

struct ReplayResult {
  std::string sequence;
  size_t frames_published = 0;           ///< by camera_source
  uint64_t last_frame_consumed = 0;      ///< the memory's, at the end
  std::vector<Eigen::Isometry3d> trajectory;  ///< world_T_camera of every frame of the folder
  std::map<uint32_t, ReplayEntity> entities;  ///< by id, at the end (removed ones are gone)
  std::vector<double> inference_ms;      ///< the detector's time per frame it ran on
  /// What the detector found in each frame it ran on, by frame seq (the folder's n-th readable frame).
  std::map<uint64_t, std::vector<ReplayDetection>> frame_detections;
  size_t detections = 0;                 ///< detections published
  double wall_s = 0;
  nlohmann::json counters;               ///< each service's health counters at the end
};

/// Runs the three processes on `options.sequence` until the memory has consumed its last frame.
/// False with `error` when a service does not start (a missing model is named) or the replay does
/// not finish within options.timeout.
bool RunReplay(const ReplayOptions& options, ReplayResult* result, std::string* error);

/// The JSON `mnemo run --mode replay` prints: the entities, the detector's speed, the pipeline's
/// counters (frames published, joined, without detections; detections without frame).
nlohmann::json ReplayJson(const ReplayResult& r);

/// A report in `dir`: map.png (top-down: the camera's path, each entity labelled at its centroid,
/// a 1 m scale bar), report.json (ReplayJson) and index.html. False with `error`.
bool WriteReplayReport(const std::string& dir, const ReplayResult& r, std::string* error);

}  // namespace mnemo::tools
