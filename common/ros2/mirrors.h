#pragma once
// The mirror topics of ROS 2 mode: what a service already publishes, also in ROS 2's standard
// types, for RViz, Foxglove, Nav2 and any ROS 2 node (docs/operations/ros2.md). They live in the
// service that owns the data (camera_source: images, camera info, /tf, detections; memory: markers;
// every service: /diagnostics) and convert a sample only while a reader is matched: with none, a
// mirror costs one matched-count check per sample (measured in tests/ros2/mirrors_test.cc).
//
// Ownership: a mirror borrows its Participant and Counters, which must outlive it. On*() run on
// the caller's thread; each mirror is fed by one thread.
#include <memory>
#include <string>

#include "core/counters.h"
#include "dds/endpoint.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "ros2/convert.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"
#include "vision_msgs/msg/Detection2DArrayPubSubTypes.h"
#include "visualization_msgs/msg/MarkerArrayPubSubTypes.h"

namespace mnemo::ros2 {

using ImageWriter = dds::Writer<sensor_msgs::msg::dds_::Image_PubSubType>;
using CameraInfoWriter = dds::Writer<sensor_msgs::msg::dds_::CameraInfo_PubSubType>;
using TfWriter = dds::Writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>;
using DetectionsWriter = dds::Writer<vision_msgs::msg::dds_::Detection2DArray_PubSubType>;
using MarkersWriter = dds::Writer<visualization_msgs::msg::dds_::MarkerArray_PubSubType>;
using DiagnosticsWriter = dds::Writer<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>;

/// Published samples are counted as "ros2/<ROS topic>" (e.g. "ros2//tf") in `counters`.
class FrameMirror {
 public:
  struct Options {
    /// Images, camera info and /tf: off when the frames came from a ROS 2 camera already
    /// (camera_source's ROS2 backend), whose driver publishes them.
    bool camera = true;
  };
  /// The writers of kRosColorImage, kRosColorInfo, kRosDepthImage, kRosDepthInfo, kRosTf,
  /// kRosTfStatic (written once now: transient local) and kRosDetections2D for `robot_id`'s camera.
  static std::unique_ptr<FrameMirror> Create(dds::Participant& participant, const std::string& robot_id,
                                             const Options& options, Counters* counters, std::string* error);
  /// Publishes the frame on every mirror topic that has a reader.
  void OnFrame(const msg::Frame& frame);
  /// True when some mirror topic has a reader (a caller may skip building what it would pass).
  bool AnyReader() const;

 private:
  FrameMirror() = default;
  Options options_;
  CameraFrameIds ids_;
  Counters* counters_ = nullptr;
  std::unique_ptr<ImageWriter> color_, depth_;
  std::unique_ptr<CameraInfoWriter> color_info_, depth_info_;
  std::unique_ptr<TfWriter> tf_, tf_static_;
  std::unique_ptr<DetectionsWriter> detections_;
  // Reused: an image is megabytes.
  RosImage image_;
  RosCameraInfo info_;
  RosTfMessage tf_msg_;
  RosDetections detections_msg_;
};

/// The memory's entities as markers (kRosMarkers, latched: RViz started later gets the current set).
class MemoryMirror {
 public:
  static std::unique_ptr<MemoryMirror> Create(dds::Participant& participant, Counters* counters, std::string* error);
  void OnState(const msg::MemoryState& state);
  /// Blocks until the markers writer matched `count` readers (it writes only while read: a
  /// reader's own "matched" can come before the writer's) or `timeout` passed.
  bool WaitForReaders(size_t count, std::chrono::milliseconds timeout);

 private:
  MemoryMirror() = default;
  Counters* counters_ = nullptr;
  std::unique_ptr<MarkersWriter> markers_;
  RosMarkers markers_msg_;
};

/// A detector's detections (mnemo/perception/detections) as vision_msgs (kRosDetections2D), for
/// the process that publishes them.
class DetectionsMirror {
 public:
  static std::unique_ptr<DetectionsMirror> Create(dds::Participant& participant, Counters* counters, std::string* error);
  void OnDetections(const msg::Detections& detections);

 private:
  DetectionsMirror() = default;
  Counters* counters_ = nullptr;
  std::unique_ptr<DetectionsWriter> writer_;
  RosDetections msg_;
};

/// A service's health on /diagnostics (kRosDiagnostics), each sample as it is published.
class DiagnosticsMirror {
 public:
  static std::unique_ptr<DiagnosticsMirror> Create(dds::Participant& participant, Counters* counters, std::string* error);
  void OnHealth(const msg::Health& health);

 private:
  DiagnosticsMirror() = default;
  Counters* counters_ = nullptr;
  std::unique_ptr<DiagnosticsWriter> writer_;
  RosDiagnostics msg_;
};

}  // namespace mnemo::ros2
