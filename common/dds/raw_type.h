#pragma once
// Samples as serialized bytes, for tools that handle every topic alike (`mnemo echo`, `hz`,
// `record`, `play`): a TopicDataType that keeps the payload (CDR with its 4-byte encapsulation
// header) instead of decoding it. It takes its name, size bound and key from mnemo's generated
// type of the same name, so it matches mnemo's endpoints exactly (keyed topics stay keyed, the
// bounded frame type keeps data-sharing) and instances keep their keys when played back.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/topic/TopicDataType.hpp>

#include "dds/endpoint.h"

namespace mnemo::dds {

struct RawSample {
  std::vector<uint8_t> bytes;  ///< encapsulation header + CDR
};

/// mnemo's generated type for `type_name` ("mnemo::msg::Health"); nullptr when not a mnemo type.
std::unique_ptr<eprosima::fastdds::dds::TopicDataType> GeneratedType(std::string_view type_name);

class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  using type = RawSample;
  /// nullptr when `type_name` is neither a mnemo type nor one of ROS 2's standard types mnemo
  /// speaks in ROS 2 mode ("sensor_msgs::msg::dds_::Image_": unkeyed and unbounded).
  static std::unique_ptr<RawPubSubType> Create(std::string_view type_name);

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override;
  /// Decodes with the generated type to compute the key; false for unkeyed types.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override;
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool is_bounded() const override { return bounded_; }

 private:
  explicit RawPubSubType(std::unique_ptr<eprosima::fastdds::dds::TopicDataType> generated);
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> generated_;
  bool bounded_ = false;
};

/// Who wrote a raw sample and when (the writer's source timestamp, ns since the Unix epoch).
struct RawMeta {
  std::string writer;
  int64_t source_ns = 0;
  bool valid_data = true;  ///< false: a disposal or unregistration of the instance, no data
};

class RawReader : public ReaderBase {
 public:
  using Callback = std::function<void(const RawSample&, const RawMeta&)>;
  /// Reads `spec` with its QoS class's reader profile. nullptr and `error` when `spec.type` is
  /// not a mnemo type or the reader cannot be made.
  /// `observer`: a tool's reader, which must never slow the stack down: best effort on frames
  /// (a reliable reader that falls behind holds back the camera's reliable writer). Events and
  /// state stay reliable: they are small, and a tool wants every one.
  static std::unique_ptr<RawReader> Create(Participant& participant, const TopicSpec& spec, Callback callback,
                                           std::string* error, bool observer = false);
  ~RawReader() override { Close(); }

 private:
  explicit RawReader(Callback cb) : callback_(std::move(cb)) {}
  void TakeAvailable(eprosima::fastdds::dds::DataReader* reader) override;
  Callback callback_;
  RawSample sample_;
};

class RawWriter : public WriterBase {
 public:
  static std::unique_ptr<RawWriter> Create(Participant& participant, const TopicSpec& spec, std::string* error);
  /// `sample.bytes` must be a payload of this topic's type (as read by a RawReader).
  bool Write(const RawSample& sample) { return WriteRaw(const_cast<RawSample*>(&sample)); }

 private:
  RawWriter() = default;
};

}  // namespace mnemo::dds
