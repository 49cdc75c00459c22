#include "dds/topics.h"

namespace mnemo::dds {

std::string_view QosClassName(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "frames";
    case QosClass::kCompressed: return "compressed";
    case QosClass::kState: return "state";
    case QosClass::kEvent: return "event";
  }
  return "?";
}

std::string_view WriterProfile(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "mnemo.frames.writer";
    case QosClass::kCompressed: return "mnemo.compressed.writer";
    case QosClass::kState: return "mnemo.state.writer";
    case QosClass::kEvent: return "mnemo.event.writer";
  }
  return "";
}

std::string_view ReaderProfile(QosClass c) {
  switch (c) {
    case QosClass::kFrames: return "mnemo.frames.reader";
    case QosClass::kCompressed: return "mnemo.compressed.reader";
    case QosClass::kState: return "mnemo.state.reader";
    case QosClass::kEvent: return "mnemo.event.reader";
  }
  return "";
}

const TopicSpec* topics::Find(std::string_view name) {
  for (const auto& t : kAll) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

}  // namespace mnemo::dds
