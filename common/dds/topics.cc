#include "dds/topics.h"

namespace mnemo::dds {

std::string_view QosClassName(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "frames";
    case QosClass::kLoanedFrames: return "loaned frames";
    case QosClass::kCompressed: return "compressed";
    case QosClass::kState: return "state";
    case QosClass::kEvent: return "event";
    case QosClass::kJournal: return "journal";
    case QosClass::kSensorData: return "sensor data";
    case QosClass::kRosInput: return "ros input";
    case QosClass::kTf: return "tf";
    case QosClass::kTfStatic: return "tf static";
    case QosClass::kRosDefault: return "ros default";
    case QosClass::kLatched: return "latched";
  }
  return "?";
}

std::string_view WriterProfile(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "mnemo.frames.writer";
    case QosClass::kLoanedFrames: return "mnemo.loaned_frames.writer";
    case QosClass::kCompressed: return "mnemo.compressed.writer";
    case QosClass::kState: return "mnemo.state.writer";
    case QosClass::kEvent: return "mnemo.event.writer";
    case QosClass::kJournal: return "mnemo.journal.writer";
    case QosClass::kSensorData: return "mnemo.ros2.sensor_data.writer";
    case QosClass::kRosInput: return "mnemo.ros2.input.writer";
    case QosClass::kTf: return "mnemo.ros2.tf.writer";
    case QosClass::kTfStatic: return "mnemo.ros2.tf_static.writer";
    case QosClass::kRosDefault: return "mnemo.ros2.default.writer";
    case QosClass::kLatched: return "mnemo.ros2.latched.writer";
  }
  return "";
}

std::string_view ReaderProfile(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "mnemo.frames.reader";
    case QosClass::kLoanedFrames: return "mnemo.loaned_frames.reader";
    case QosClass::kCompressed: return "mnemo.compressed.reader";
    case QosClass::kState: return "mnemo.state.reader";
    case QosClass::kEvent: return "mnemo.event.reader";
    case QosClass::kJournal: return "mnemo.journal.reader";
    case QosClass::kSensorData: return "mnemo.ros2.sensor_data.reader";
    case QosClass::kRosInput: return "mnemo.ros2.input.reader";
    case QosClass::kTf: return "mnemo.ros2.tf.reader";
    case QosClass::kTfStatic: return "mnemo.ros2.tf_static.reader";
    case QosClass::kRosDefault: return "mnemo.ros2.default.reader";
    case QosClass::kLatched: return "mnemo.ros2.latched.reader";
  }
  return "";
}

const TopicSpec* topics::Find(std::string_view name) {
  for (const auto& t : kAll) {
    if (t.name == name) return &t;
  }
  for (const auto& t : kRos2) {
    if (t.name == name || t.name.substr(2) == name) return &t;  // "rt/tf" or "/tf"
  }
  // mnemo's own by their ROS 2 names: "rt/mnemo/health", "/mnemo/health".
  if (name.substr(0, 3) == "rt/") return Find(name.substr(3));
  if (name.substr(0, 1) == "/") return Find(name.substr(1));
  return nullptr;
}

}  // namespace mnemo::dds
