#pragma once
// mnemo's messages as ROS 2's standard ones (the mirror topics of ROS 2 mode) and back (the ROS 2
// camera input). The ROS 2 types are fastddsgen's from idl/ros2/idl, the layout rmw puts on the
// wire; no DDS entity here.
//
// Frames (REP 103, REP 105): mnemo's world is ROS's `map`. A camera's image is in
// "<robot>/camera_color_optical_frame" (x right, y down, z forward: what mnemo's world_T_camera
// holds); /tf carries map -> "<robot>/camera_link" (x forward, y left, z up) and /tf_static the
// fixed rotation "<robot>/camera_link" -> "<robot>/camera_color_optical_frame", as a RealSense
// driver publishes them.
#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "tf2_msgs/msg/TFMessage.h"
#include "vision_msgs/msg/Detection2DArray.h"
#include "visualization_msgs/msg/MarkerArray.h"

namespace mnemo::ros2 {

using RosImage = sensor_msgs::msg::dds_::Image_;
using RosCameraInfo = sensor_msgs::msg::dds_::CameraInfo_;
using RosTfMessage = tf2_msgs::msg::dds_::TFMessage_;
using RosTransform = geometry_msgs::msg::dds_::TransformStamped_;
using RosDetections = vision_msgs::msg::dds_::Detection2DArray_;
using RosMarkers = visualization_msgs::msg::dds_::MarkerArray_;
using RosDiagnostics = diagnostic_msgs::msg::dds_::DiagnosticArray_;
using RosTime = builtin_interfaces::msg::dds_::Time_;

/// The TF frame names of a robot's camera.
struct CameraFrameIds {
  std::string map = "map";
  std::string link;     ///< "<robot>/camera_link"
  std::string optical;  ///< "<robot>/camera_color_optical_frame"
};
CameraFrameIds CameraFramesOf(const std::string& robot_id);

/// link_T_optical: the fixed rotation from a camera's link frame (x forward, z up) to its optical
/// frame (x right, y down, z forward).
Eigen::Isometry3d LinkToOptical();

/// builtin_interfaces/Time of mnemo's Time (seconds since the epoch; ROS 2 keeps them in int32).
RosTime ToRos(const msg::Time& t);
msg::Time FromRos(const RosTime& t);
int64_t Nanoseconds(const RosTime& t);

/// sensor_msgs/Image of the frame's colour: rgb8, step 3*width.
void ColorImage(const msg::Frame& f, const std::string& frame_id, RosImage* out);
/// sensor_msgs/Image of the frame's depth: 16UC1 in millimetres, 0 invalid (REP 118's "OpenNI raw").
void DepthImage(const msg::Frame& f, const std::string& frame_id, RosImage* out);
/// sensor_msgs/CameraInfo of the frame's pinhole intrinsics (plumb_bob, no distortion; the depth
/// is registered to the colour image, so both images share it).
void CameraInfo(const msg::Frame& f, const std::string& frame_id, RosCameraInfo* out);
/// map -> link of the frame's camera pose, stamped with the frame.
void CameraTransform(const msg::Frame& f, const CameraFrameIds& ids, RosTfMessage* out);
/// link -> optical, the static transform.
void StaticCameraTransform(const CameraFrameIds& ids, RosTfMessage* out);
/// vision_msgs/Detection2DArray of the detections a frame carries (a simulated camera's), or of a
/// detector's (mnemo/perception/detections). class_id is the label, id the detection's index.
void FrameDetections(const msg::Frame& f, const std::string& frame_id, RosDetections* out);
void DetectorDetections(const msg::Detections& d, const std::string& frame_id, RosDetections* out);
/// visualization_msgs/MarkerArray of a memory state, in `map`: first a DELETEALL of the robot's
/// namespaces (entities the memory removed disappear), then per entity a sphere (an object) or a
/// cube (furniture of the static map) at its centroid, coloured by category, and a text marker
/// with its name above it.
void MemoryMarkers(const msg::MemoryState& s, RosMarkers* out);
/// diagnostic_msgs/DiagnosticArray of one health sample: one status named "mnemo/<service>",
/// level from the service state, its last error as the message, its counters as values.
void HealthDiagnostics(const msg::Health& h, RosDiagnostics* out);

}  // namespace mnemo::ros2
