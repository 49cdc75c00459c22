#pragma once
// Typed RAII writers and readers over fastddsgen types. `PubSubType` is the generated
// `FooPubSubType`; the message type is its `type` member. QoS comes from the topic's class.
//
// Ownership: an endpoint borrows its Participant, which must outlive it. Reader callbacks run on
// a Fast DDS listener thread, one at a time per reader; keep them short or hand work to a queue.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "dds/participant.h"

namespace mnemo::dds {

/// A writer's identity as readers see it (its GUID as 32 hex digits): the sample's
/// publication_handle and the matched status's last_publication_handle.
std::string WriterIdOf(const eprosima::fastrtps::rtps::InstanceHandle_t& handle);

/// What a reader knows about a sample besides its data.
struct SampleMeta {
  std::string writer;  ///< WriterIdOf(publication_handle)
};

class WriterBase : public eprosima::fastdds::dds::DataWriterListener {
 public:
  ~WriterBase() override;
  /// Blocks until at least `count` readers matched or `timeout` passed; true when matched.
  bool WaitForMatched(size_t count, std::chrono::milliseconds timeout);
  /// Blocks until at most `count` readers are matched (a dead one is dropped once its lease ran
  /// out) or `timeout` passed; true when so.
  bool WaitForMatchedAtMost(size_t count, std::chrono::milliseconds timeout);
  size_t matched() const;
  /// Blocks until every matched reliable reader acknowledged what was written.
  bool WaitForAcknowledgments(std::chrono::milliseconds timeout);
  const TopicSpec& spec() const { return spec_; }
  eprosima::fastdds::dds::DataWriter* raw() { return writer_; }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override;

 protected:
  bool Init(Participant& participant, const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
            std::string* error);
  bool WriteRaw(void* sample) { return writer_->write(sample); }
  bool DisposeRaw(void* sample);

 private:
  Participant* participant_ = nullptr;
  TopicSpec spec_{};
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  size_t matched_ = 0;
};

template <class PubSubType>
class Writer : public WriterBase {
 public:
  using Message = typename PubSubType::type;

  static std::unique_ptr<Writer> Create(Participant& participant, const TopicSpec& spec, std::string* error) {
    std::unique_ptr<Writer> w(new Writer());
    if (!w->Init(participant, spec, eprosima::fastdds::dds::TypeSupport(new PubSubType()), error)) return nullptr;
    return w;
  }

  /// False when Fast DDS refused the sample (e.g. history full past max_blocking_time).
  bool Write(const Message& message) { return WriteRaw(const_cast<Message*>(&message)); }
  /// Disposes the instance of `message`'s key: a keyed transient-local topic then stops handing
  /// it to late joiners (a finished task is not the current one any more). True and nothing done
  /// on an unkeyed topic (ROS 2 mode), whose readers judge a sample by its episode.
  bool Dispose(const Message& message) { return DisposeRaw(const_cast<Message*>(&message)); }

 private:
  Writer() = default;
};

class ReaderBase : public eprosima::fastdds::dds::DataReaderListener {
 public:
  ~ReaderBase() override;
  bool WaitForMatched(size_t count, std::chrono::milliseconds timeout);
  size_t matched() const;
  /// Samples delivered to the callback.
  int64_t received() const { return received_.load(); }
  /// True while the writer with this id (SampleMeta::writer) is matched: it has not gone away.
  bool WriterMatched(const std::string& writer) const;
  /// Writers matched so far, each new match counted (a writer that comes back counts again).
  uint64_t writers_matched_total() const { return writers_matched_total_.load(); }
  /// Samples Fast DDS reported lost or rejected (resource limits), plus callback failures.
  int64_t lost() const { return lost_.load(); }
  const TopicSpec& spec() const { return spec_; }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader*,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override;

 protected:
  /// `qos`: instead of the topic class's reader profile (tools' observer readers).
  bool Init(Participant& participant, const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
            std::string* error, const eprosima::fastdds::dds::DataReaderQos* qos = nullptr);
  /// Deletes the DataReader after any callback in flight returned. Derived classes call it from
  /// their destructor, while their TakeAvailable() is still valid.
  void Close();
  /// Takes every available sample and delivers it; called under callback_mutex_.
  virtual void TakeAvailable(eprosima::fastdds::dds::DataReader* reader) = 0;

  std::atomic<int64_t> received_{0};
  std::atomic<int64_t> lost_{0};
  std::atomic<uint64_t> writers_matched_total_{0};

 private:
  Participant* participant_ = nullptr;
  TopicSpec spec_{};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::mutex callback_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  size_t matched_ = 0;
  std::set<std::string> matched_writers_;
};

template <class PubSubType>
class Reader : public ReaderBase {
 public:
  using Message = typename PubSubType::type;
  /// Gets each valid sample; the reference is valid only during the call.
  using Callback = std::function<void(const Message&)>;
  using MetaCallback = std::function<void(const Message&, const SampleMeta&)>;

  /// `qos`: instead of the topic class's reader profile (e.g. Participant::JournalReplayQos()).
  static std::unique_ptr<Reader> Create(Participant& participant, const TopicSpec& spec, Callback callback,
                                        std::string* error, const eprosima::fastdds::dds::DataReaderQos* qos = nullptr) {
    return CreateWithMeta(participant, spec, [cb = std::move(callback)](const Message& m, const SampleMeta&) { cb(m); }, error,
                          qos);
  }
  /// As Create, with who wrote each sample.
  static std::unique_ptr<Reader> CreateWithMeta(Participant& participant, const TopicSpec& spec, MetaCallback callback,
                                                std::string* error,
                                                const eprosima::fastdds::dds::DataReaderQos* qos = nullptr) {
    std::unique_ptr<Reader> r(new Reader(std::move(callback)));
    if (!r->Init(participant, spec, eprosima::fastdds::dds::TypeSupport(new PubSubType()), error, qos)) return nullptr;
    return r;
  }

  ~Reader() override { Close(); }

 private:
  explicit Reader(MetaCallback cb) : callback_(std::move(cb)) {}

  void TakeAvailable(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;  // disposal/unregistration notices carry no data
      ++received_;
      meta_.writer = WriterIdOf(info.publication_handle);
      callback_(sample_, meta_);
    }
  }

  MetaCallback callback_;
  Message sample_;  // reused: frames are megabytes, reallocating them per sample is waste
  SampleMeta meta_;
};

}  // namespace mnemo::dds
