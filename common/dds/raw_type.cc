#include "dds/raw_type.h"

#include <cstring>
#include <map>

#include "mnemo/msg/feedbackPubSubTypes.h"
#include "mnemo/msg/healthPubSubTypes.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/perceptionPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/planningPubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/trainingPubSubTypes.h"
#include "mnemo/msg/typesPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/names.h"

namespace mnemo::dds {

using eprosima::fastdds::dds::TopicDataType;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

template <class T>
std::unique_ptr<TopicDataType> Make() {
  return std::make_unique<T>();
}

}  // namespace

std::unique_ptr<TopicDataType> GeneratedType(std::string_view type_name) {
  using Factory = std::unique_ptr<TopicDataType> (*)();
  // Every type a mnemo topic carries (topics.h); the others are only nested in these.
  static const std::map<std::string, Factory, std::less<>> kTypes = {
      {"mnemo::msg::Frame", &Make<msg::FramePubSubType>},
      {"mnemo::msg::PlainFrame", &Make<msg::PlainFramePubSubType>},
      {"mnemo::msg::CompressedFrame", &Make<msg::CompressedFramePubSubType>},
      {"mnemo::msg::Detections", &Make<msg::DetectionsPubSubType>},
      {"mnemo::msg::RobotState", &Make<msg::RobotStatePubSubType>},
      {"mnemo::msg::StaticMap", &Make<msg::StaticMapPubSubType>},
      {"mnemo::msg::GroundTruth", &Make<msg::GroundTruthPubSubType>},
      {"mnemo::msg::ActionResult", &Make<msg::ActionResultPubSubType>},
      {"mnemo::msg::MemoryUpdate", &Make<msg::MemoryUpdatePubSubType>},
      {"mnemo::msg::MemoryState", &Make<msg::MemoryStatePubSubType>},
      {"mnemo::msg::Task", &Make<msg::TaskPubSubType>},
      {"mnemo::msg::Action", &Make<msg::ActionPubSubType>},
      {"mnemo::msg::TaskStatus", &Make<msg::TaskStatusPubSubType>},
      {"mnemo::msg::StepFeedback", &Make<msg::StepFeedbackPubSubType>},
      {"mnemo::msg::TaskFeedback", &Make<msg::TaskFeedbackPubSubType>},
      {"mnemo::msg::EpisodeRecord", &Make<msg::EpisodeRecordPubSubType>},
      {"mnemo::msg::EpisodeAssignment", &Make<msg::EpisodeAssignmentPubSubType>},
      {"mnemo::msg::PolicyUpdate", &Make<msg::PolicyUpdatePubSubType>},
      {"mnemo::msg::Health", &Make<msg::HealthPubSubType>},
      {"mnemo::msg::TypeDescription", &Make<msg::TypeDescriptionPubSubType>},
  };
  auto it = kTypes.find(type_name);
  if (it == kTypes.end()) return nullptr;
  return it->second();
}

std::unique_ptr<RawPubSubType> RawPubSubType::Create(std::string_view type_name) {
  if (auto generated = GeneratedType(type_name)) {
    return std::unique_ptr<RawPubSubType>(new RawPubSubType(std::move(generated)));
  }
  // One of ROS 2's standard types mnemo speaks (the kRos2 topics): unkeyed and unbounded, as
  // rmw registers them; the payload is copied as it came, so no generated type is needed.
  if (type_name.find("::msg::dds_::") != std::string_view::npos &&
      ros2::BuiltinStore().Find(ros2::InterfaceName(type_name))) {
    std::unique_ptr<RawPubSubType> t(new RawPubSubType(nullptr));
    t->setName(std::string(type_name).c_str());
    t->m_typeSize = 4096;  // an initial payload size only: payloads are sized per sample
    t->m_isGetKeyDefined = false;
    return t;
  }
  return nullptr;
}

RawPubSubType::RawPubSubType(std::unique_ptr<TopicDataType> generated) : generated_(std::move(generated)) {
  if (!generated_) return;
  setName(generated_->getName());
  m_typeSize = generated_->m_typeSize;
  m_isGetKeyDefined = generated_->m_isGetKeyDefined;
  bounded_ = generated_->is_bounded();
}

bool RawPubSubType::serialize(void* data, SerializedPayload_t* payload) {
  const auto* s = static_cast<RawSample*>(data);
  if (s->bytes.size() < 4 || s->bytes.size() > payload->max_size) return false;
  std::memcpy(payload->data, s->bytes.data(), s->bytes.size());
  payload->length = static_cast<uint32_t>(s->bytes.size());
  payload->encapsulation = s->bytes[1] == 1 ? CDR_LE : CDR_BE;
  return true;
}

bool RawPubSubType::deserialize(SerializedPayload_t* payload, void* data) {
  auto* s = static_cast<RawSample*>(data);
  s->bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  const auto* s = static_cast<RawSample*>(data);
  return [s] { return static_cast<uint32_t>(s->bytes.size()); };
}

bool RawPubSubType::getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) {
  if (!m_isGetKeyDefined || !generated_) return false;
  auto* s = static_cast<RawSample*>(data);
  SerializedPayload_t payload(static_cast<uint32_t>(s->bytes.size()));
  std::memcpy(payload.data, s->bytes.data(), s->bytes.size());
  payload.length = static_cast<uint32_t>(s->bytes.size());
  void* typed = generated_->createData();
  const bool ok = generated_->deserialize(&payload, typed) && generated_->getKey(typed, handle, force_md5);
  generated_->deleteData(typed);
  return ok;
}

std::unique_ptr<RawReader> RawReader::Create(Participant& participant, const TopicSpec& spec, Callback callback,
                                             std::string* error, bool observer) {
  auto type = RawPubSubType::Create(spec.type);
  if (!type) {
    *error = "type '" + std::string(spec.type) + "' of " + std::string(spec.name) + " is not a mnemo or known ROS 2 type";
    return nullptr;
  }
  std::unique_ptr<RawReader> r(new RawReader(std::move(callback)));
  eprosima::fastdds::dds::DataReaderQos qos = participant.ReaderQos(spec.qos);
  if (observer && (IsRawFrames(spec.qos) || spec.qos == QosClass::kRosInput)) {
    qos.reliability().kind = eprosima::fastdds::dds::BEST_EFFORT_RELIABILITY_QOS;
  }
  if (!r->Init(participant, spec, eprosima::fastdds::dds::TypeSupport(type.release()), error, &qos)) return nullptr;
  return r;
}

void RawReader::TakeAvailable(eprosima::fastdds::dds::DataReader* reader) {
  eprosima::fastdds::dds::SampleInfo info;
  RawMeta meta;
  while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    meta.valid_data = info.valid_data;
    meta.writer = WriterIdOf(info.publication_handle);
    meta.source_ns = static_cast<int64_t>(info.source_timestamp.seconds()) * 1000000000LL +
                     info.source_timestamp.nanosec();
    if (!info.valid_data) sample_.bytes.clear();
    ++received_;
    callback_(sample_, meta);
  }
}

std::unique_ptr<RawWriter> RawWriter::Create(Participant& participant, const TopicSpec& spec, std::string* error) {
  auto type = RawPubSubType::Create(spec.type);
  if (!type) {
    *error = "type '" + std::string(spec.type) + "' of " + std::string(spec.name) + " is not a mnemo or known ROS 2 type";
    return nullptr;
  }
  std::unique_ptr<RawWriter> w(new RawWriter());
  if (!w->Init(participant, spec, eprosima::fastdds::dds::TypeSupport(type.release()), error)) return nullptr;
  return w;
}

}  // namespace mnemo::dds
