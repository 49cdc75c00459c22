#pragma once
// What a ROS 2 RGB-D driver publishes, assembled into mnemo frames (camera_source's ROS2 backend):
// a colour and a depth image of one moment (stamps within a slop, as
// message_filters' ApproximateTime pairs them), the newest camera info of their size, and the
// camera's pose in the map from TF at the colour image's stamp. No DDS entity: the adapter
// (ros2_camera.h) feeds it what its readers take, and publishes what it returns.
//
// Accepted: colour rgb8, bgr8, rgba8, bgra8; depth 16UC1 or mono16 (depth_units_per_m, REP 118's
// millimetres by default) and 32FC1 (metres, NaN invalid); either byte order; a row step longer
// than the row; the depth registered to the colour image (the same size: aligned_depth_to_color);
// at most 640x480 (mnemo::msg::Frame's bound; resize at the driver). Anything else is a rejection,
// counted under its reason and never a crash.
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "ros2/convert.h"
#include "ros2/tf_buffer.h"

namespace mnemo::ros2 {

struct RgbdFrame {
  int64_t stamp_ns = 0;    ///< the colour image's header stamp: when it was taken
  std::string frame_id;    ///< the camera's optical frame (x right, y down, z forward)
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels
  std::vector<uint8_t> rgb;        ///< rgb8, width * height * 3
  std::vector<uint16_t> depth_mm;  ///< millimetres along z, 0 invalid, registered to rgb
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();  ///< map_T_optical, metres
  std::chrono::steady_clock::time_point received;  ///< when its colour image came in
};

class RgbdAssembler {
 public:
  using Clock = std::chrono::steady_clock;
  struct Options {
    std::string map_frame = "map";
    std::string camera_frame;            ///< empty: the colour image's header.frame_id
    int64_t sync_slop_ns = 10'000'000;   ///< colour and depth of one frame: stamps at most this apart
    Clock::duration tf_timeout = std::chrono::milliseconds(500);  ///< a pair waits this long for its pose
    double depth_units_per_m = 1000;     ///< 16UC1 / mono16 units
    size_t max_queued = 30;              ///< images kept per stream while their partner is late
  };
  /// A refused input: `counter` names the reason ("ros2_camera/no_pose"), `what` the input,
  /// `why` the detail. Called from whichever Add or Take refused it.
  using Reject = std::function<void(const std::string& counter, const std::string& what, const std::string& why)>;

  RgbdAssembler(const Options& options, Reject reject);

  void AddColor(const RosImage& image, Clock::time_point now);
  void AddDepth(const RosImage& image, Clock::time_point now);
  void AddCameraInfo(const RosCameraInfo& info);
  void AddTf(const RosTfMessage& tf, bool is_static);

  /// The frames complete now, oldest first. A pair whose pose (or camera info) has not come
  /// within tf_timeout of its colour image is rejected; the ones after it wait their turn.
  std::vector<RgbdFrame> Take(Clock::time_point now);

  const TfBuffer& tf() const { return tf_; }

 private:
  struct Image {
    int64_t stamp_ns = 0;
    std::string frame_id;
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
    std::vector<uint16_t> depth_mm;
    Clock::time_point received;
  };
  struct Intrinsics {
    int width = 0, height = 0;
    double fx = 0, fy = 0, cx = 0, cy = 0;
  };
  bool ColorOf(const RosImage& in, Image* out, std::string* why) const;
  bool DepthOf(const RosImage& in, Image* out, std::string* why) const;
  void Pair();

  Options options_;
  Reject reject_;
  TfBuffer tf_;
  std::optional<Intrinsics> intrinsics_;
  std::deque<Image> colors_, depths_;
  std::deque<std::pair<Image, Image>> pairs_;  // colour, depth: waiting for their pose
};

}  // namespace mnemo::ros2
