#pragma once
// The topic contract: every mnemo topic's name, type and QoS class in one table. `mnemo topics`
// and the topic table in docs/architecture.md are made from this list.
#include <array>
#include <string_view>

namespace mnemo::dds {

/// QoS classes; each maps to a writer/reader profile pair in deploy/fastdds/mnemo_profiles.xml.
enum class QosClass {
  kFrames,      ///< raw frames: RELIABLE, KEEP_LAST 4, VOLATILE, data-sharing between local processes
  /// Lent raw frames (plain types, zero-copy on one host): BEST_EFFORT, KEEP_LAST 4, VOLATILE,
  /// data-sharing. Best effort because on data-sharing reliability adds nothing a reader can use (a
  /// frame is lost only when the writer's pool wraps before the reader took it, reliable or not)
  /// and costs latency: measured 0.09-0.19 ms p50 reliable against 0.02-0.03 ms best effort
  /// (`mnemo bench transport`). Off this host such a topic fragments and loses: remote readers
  /// take the compressed topic.
  kLoanedFrames,
  kCompressed,  ///< compressed frames: BEST_EFFORT, KEEP_LAST 2 (a late frame is worth nothing)
  kState,       ///< RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per key: late joiners get the current value
  kEvent,       ///< RELIABLE, VOLATILE, KEEP_ALL: nothing is silently dropped
  /// An episode's events: RELIABLE; writers TRANSIENT_LOCAL KEEP_LAST kJournalDepth per key, readers
  /// VOLATILE KEEP_ALL, except the feedback collector's, which ask TRANSIENT_LOCAL (JournalReplayQos):
  /// a collector that comes back (restarted, or resumed after a stop longer than the lease, when
  /// the writers had dropped it) reads the recent events again. Other readers get nothing old.
  kJournal,
  // ROS 2 mode only (service.dds.ros2): the QoS ROS 2 users expect of these topics.
  kSensorData,  ///< BEST_EFFORT, VOLATILE, KEEP_LAST 5: rclcpp::SensorDataQoS (image mirrors)
  kRosInput,    ///< RELIABLE, VOLATILE, KEEP_LAST 5: readers of a ROS 2 camera (a reliable driver: no loss)
  kTf,          ///< RELIABLE, VOLATILE, KEEP_LAST 100: tf2_ros's DynamicBroadcasterQoS / listener
  kTfStatic,    ///< RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 (readers 100): tf2_ros's static broadcaster / listener
  kRosDefault,  ///< RELIABLE, VOLATILE, KEEP_LAST 10: rclcpp's default (detections, diagnostics)
  kLatched,     ///< RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1: the current value for late joiners (markers)
};

/// Every class, for checking that a profiles file has them all.
inline constexpr std::array<QosClass, 12> kAllQosClasses{
    QosClass::kFrames,   QosClass::kLoanedFrames, QosClass::kCompressed, QosClass::kState,    QosClass::kEvent,      QosClass::kJournal, QosClass::kSensorData,
    QosClass::kRosInput, QosClass::kTf,         QosClass::kTfStatic, QosClass::kRosDefault, QosClass::kLatched};
/// What a journal writer keeps per robot: about 20 episodes of 50 steps (an action, its result and
/// the judge's step feedback each), a few hundred kB.
inline constexpr int kJournalDepth = 4096;

std::string_view QosClassName(QosClass c);
/// Raw frames, copied or lent: in the host's frames partition, and best effort for observers.
inline bool IsRawFrames(QosClass c) { return c == QosClass::kFrames || c == QosClass::kLoanedFrames; }
/// Fast DDS profile names, e.g. "mnemo.state.writer".
std::string_view WriterProfile(QosClass c);
std::string_view ReaderProfile(QosClass c);

struct TopicSpec {
  std::string_view name;         ///< DDS topic name
  std::string_view type;         ///< IDL type, as registered
  QosClass qos;
};

namespace topics {
inline constexpr TopicSpec kFrames{"mnemo/camera/frames", "mnemo::msg::Frame", QosClass::kFrames};
// The same raw frames as plain types (PlainFrame), lent from the writer's data-sharing pool and
// read in place by readers on this host: no serialisation, one copy out at the reader. The
// memory reads both raw topics; camera_source writes either or both (publish_lent, publish_raw).
inline constexpr TopicSpec kLentFrames{"mnemo/camera/frames_lent", "mnemo::msg::PlainFrame", QosClass::kLoanedFrames};
inline constexpr TopicSpec kCompressedFrames{"mnemo/camera/frames_compressed", "mnemo::msg::CompressedFrame",
                                             QosClass::kCompressed};
// A real detector's output per frame (Frame.seq), for frames that carry no detections of their own.
inline constexpr TopicSpec kDetections{"mnemo/perception/detections", "mnemo::msg::Detections", QosClass::kEvent};
inline constexpr TopicSpec kRobotState{"mnemo/robot/state", "mnemo::msg::RobotState", QosClass::kState};
inline constexpr TopicSpec kStaticMap{"mnemo/world/static_map", "mnemo::msg::StaticMap", QosClass::kState};
inline constexpr TopicSpec kGroundTruth{"mnemo/world/ground_truth", "mnemo::msg::GroundTruth", QosClass::kState};
inline constexpr TopicSpec kActionResults{"mnemo/robot/action_results", "mnemo::msg::ActionResult", QosClass::kJournal};
inline constexpr TopicSpec kMemoryUpdates{"mnemo/memory/updates", "mnemo::msg::MemoryUpdate", QosClass::kEvent};
inline constexpr TopicSpec kMemoryState{"mnemo/memory/state", "mnemo::msg::MemoryState", QosClass::kState};
// The current task per robot (keyed by robot_id), transient-local so a planner or judge that
// starts or restarts after the task was sent still gets it; its writer disposes it once it ended.
inline constexpr TopicSpec kTasks{"mnemo/planner/tasks", "mnemo::msg::Task", QosClass::kState};
inline constexpr TopicSpec kActions{"mnemo/planner/actions", "mnemo::msg::Action", QosClass::kJournal};
inline constexpr TopicSpec kTaskStatus{"mnemo/planner/task_status", "mnemo::msg::TaskStatus", QosClass::kEvent};
inline constexpr TopicSpec kStepFeedback{"mnemo/feedback/step", "mnemo::msg::StepFeedback", QosClass::kJournal};
inline constexpr TopicSpec kTaskFeedback{"mnemo/feedback/task", "mnemo::msg::TaskFeedback", QosClass::kJournal};
inline constexpr TopicSpec kEpisodeRecords{"mnemo/feedback/episodes", "mnemo::msg::EpisodeRecord", QosClass::kEvent};
inline constexpr TopicSpec kAssignments{"mnemo/trainer/assignments", "mnemo::msg::EpisodeAssignment", QosClass::kJournal};
inline constexpr TopicSpec kPolicy{"mnemo/trainer/policy", "mnemo::msg::PolicyUpdate", QosClass::kState};
inline constexpr TopicSpec kHealth{"mnemo/health", "mnemo::msg::Health", QosClass::kState};

// The IDL of every type written on the domain, one sample per type: mnemo sends no XTypes type
// objects in discovery, so this is where tools (mnemo echo, recorders) learn the types.
inline constexpr TopicSpec kTypes{"mnemo/types", "mnemo::msg::TypeDescription", QosClass::kState};

inline constexpr std::array<TopicSpec, 20> kAll{
    kFrames, kLentFrames, kCompressedFrames, kDetections, kRobotState, kStaticMap, kGroundTruth, kActionResults, kMemoryUpdates, kMemoryState,
    kTasks, kActions, kTaskStatus, kStepFeedback, kTaskFeedback, kEpisodeRecords, kAssignments, kPolicy, kHealth,
    kTypes};

// ROS 2 mode only (service.dds.ros2): topics in ROS 2's standard types under their ROS 2 names
// ("rt/..."), see docs/operations/ros2.md. The mirrors publish only while a reader is matched.
inline constexpr TopicSpec kRosColorImage{"rt/mnemo/camera/color/image_raw", "sensor_msgs::msg::dds_::Image_",
                                          QosClass::kSensorData};
inline constexpr TopicSpec kRosColorInfo{"rt/mnemo/camera/color/camera_info", "sensor_msgs::msg::dds_::CameraInfo_",
                                         QosClass::kSensorData};
inline constexpr TopicSpec kRosDepthImage{"rt/mnemo/camera/aligned_depth_to_color/image_raw",
                                          "sensor_msgs::msg::dds_::Image_", QosClass::kSensorData};
inline constexpr TopicSpec kRosDepthInfo{"rt/mnemo/camera/aligned_depth_to_color/camera_info",
                                         "sensor_msgs::msg::dds_::CameraInfo_", QosClass::kSensorData};
inline constexpr TopicSpec kRosTf{"rt/tf", "tf2_msgs::msg::dds_::TFMessage_", QosClass::kTf};
inline constexpr TopicSpec kRosTfStatic{"rt/tf_static", "tf2_msgs::msg::dds_::TFMessage_", QosClass::kTfStatic};
inline constexpr TopicSpec kRosDetections2D{"rt/mnemo/perception/detections_2d",
                                            "vision_msgs::msg::dds_::Detection2DArray_", QosClass::kRosDefault};
inline constexpr TopicSpec kRosMarkers{"rt/mnemo/memory/markers", "visualization_msgs::msg::dds_::MarkerArray_",
                                       QosClass::kLatched};
inline constexpr TopicSpec kRosDiagnostics{"rt/diagnostics", "diagnostic_msgs::msg::dds_::DiagnosticArray_",
                                           QosClass::kRosDefault};
// A ROS 2 RGB-D camera (camera_source's ROS2 backend; names configurable, see ros2.proto).
inline constexpr TopicSpec kRosCameraColor{"rt/camera/color/image_raw", "sensor_msgs::msg::dds_::Image_",
                                           QosClass::kRosInput};
inline constexpr TopicSpec kRosCameraDepth{"rt/camera/aligned_depth_to_color/image_raw",
                                           "sensor_msgs::msg::dds_::Image_", QosClass::kRosInput};
inline constexpr TopicSpec kRosCameraInfo{"rt/camera/color/camera_info", "sensor_msgs::msg::dds_::CameraInfo_",
                                          QosClass::kRosInput};

inline constexpr std::array<TopicSpec, 12> kRos2{kRosColorImage, kRosColorInfo, kRosDepthImage, kRosDepthInfo,
                                                 kRosTf,         kRosTfStatic,  kRosDetections2D, kRosMarkers,
                                                 kRosDiagnostics, kRosCameraColor, kRosCameraDepth, kRosCameraInfo};

/// The topic named `name` in kAll or kRos2; nullptr if none. mnemo's topics are also found by
/// their ROS 2 names ("rt/mnemo/health", "/mnemo/health"), kRos2's by theirs ("/tf").
const TopicSpec* Find(std::string_view name);
}  // namespace topics

/// A topic in ROS 2's standard types, under its ROS 2 name already (kRos2).
inline bool IsRos2Topic(const TopicSpec& t) { return t.name.substr(0, 3) == "rt/"; }
/// Raw frames keep their mnemo name and bounded type in ROS 2 mode: data-sharing needs the bounded
/// type, they stay in their host's partition (which ROS 2 never uses), and a slow ROS 2 reader of
/// 1.5 MB samples must not hold back the camera's reliable writer (docs/operations/ros2.md).
inline bool KeepsMnemoName(const TopicSpec& t) { return IsRawFrames(t.qos); }

}  // namespace mnemo::dds
