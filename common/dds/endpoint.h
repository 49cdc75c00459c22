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
#include <optional>
#include <set>
#include <string>
#include <utility>

#include <fastdds/dds/core/LoanableSequence.hpp>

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
  /// Readers matched so far, each new match counted (a reader that comes back counts again): a
  /// sample written before the count moved may have missed the newcomer (volatile durability).
  uint64_t readers_matched_total() const { return readers_matched_total_.load(); }
  /// The readers matched now, by id (WriterIdOf of the reader's handle: its participant's prefix,
  /// then its entity id; Participant::OriginOf tells whose it is).
  std::vector<std::string> matched_readers() const;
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
  /// A sample in the writer's pool (data-sharing: in shared memory), or nullptr when the type is
  /// not plain or the pool is exhausted (every slot lent out or unacknowledged), with `*why`.
  void* LoanRaw(std::string* why);
  void DiscardLoanRaw(void* sample);

 private:
  Participant* participant_ = nullptr;
  TopicSpec spec_{};
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  size_t matched_ = 0;
  std::set<std::string> matched_readers_;
  std::atomic<uint64_t> readers_matched_total_{0};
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

  /// A sample lent by the writer, for plain types only (fixed arrays and primitives: PlainFrame).
  /// It lives in the writer's pool, which data-sharing puts in shared memory, so a reader on this
  /// host reads the very bytes written into it: fill it in place and Publish() it. Its contents
  /// are NOT initialised: a slot comes back with whatever an earlier sample left in it, so write
  /// every field a reader reads. A Loan dropped unpublished returns to the pool. Move-only; it
  /// must not outlive its Writer.
  class Loan {
   public:
    Loan() = default;
    Loan(Loan&& o) noexcept : writer_(o.writer_), sample_(std::exchange(o.sample_, nullptr)) {}
    Loan& operator=(Loan&& o) noexcept {
      Release();
      writer_ = o.writer_;
      sample_ = std::exchange(o.sample_, nullptr);
      return *this;
    }
    Loan(const Loan&) = delete;
    Loan& operator=(const Loan&) = delete;
    ~Loan() { Release(); }
    explicit operator bool() const { return sample_ != nullptr; }
    Message& operator*() const { return *static_cast<Message*>(sample_); }
    Message* operator->() const { return static_cast<Message*>(sample_); }

   private:
    friend class Writer;
    Loan(Writer* w, void* s) : writer_(w), sample_(s) {}
    void Release() {
      if (sample_) writer_->DiscardLoanRaw(std::exchange(sample_, nullptr));
    }
    Writer* writer_ = nullptr;
    void* sample_ = nullptr;
  };

  /// An empty Loan, with `*why`, when the type is not plain or the pool is exhausted.
  Loan Borrow(std::string* why) { return Loan(this, LoanRaw(why)); }
  /// Publishes a lent sample; the loan is spent either way (a refused one goes back to the pool).
  bool Publish(Loan&& loan) {
    void* s = std::exchange(loan.sample_, nullptr);
    if (!s) return false;
    if (WriteRaw(s)) return true;
    DiscardLoanRaw(s);
    return false;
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

/// A reader that takes samples by loan, for plain types on data-sharing (PlainFrame): the sample
/// is read where the writer wrote it, in the writer's shared-memory pool, never copied by DDS.
///
/// Each sample goes through two steps. `decode` runs while the loan is held and pulls out what
/// the application keeps (a copy of the pixels it needs, or a digest); the loan is returned as
/// soon as it returns, so a slow `apply` holds no slot of the writer's pool. `apply` then gets
/// the decoded value. A writer may reuse a slot whose sample a reader still holds (its pool is
/// its history depth plus one, and KEEP_LAST overwrites the oldest): the sample is then checked
/// after `decode` (DataReader::is_sample_valid), and one overwritten while it was decoded is
/// dropped, never applied, and counted in overwritten() and lost(). Until that check the bytes
/// may be changing under `decode`: it must bound every length it reads (`color_bytes`,
/// `detection_count`) by its array's size before using it as an index. `decode` returning nullopt
/// drops a sample too (counted by the caller, e.g. a malformed frame); one that throws has its
/// loan returned and is counted in lost().
template <class PubSubType, class Decoded>
class LoanReader : public ReaderBase {
 public:
  using Message = typename PubSubType::type;
  using Decode = std::function<std::optional<Decoded>(const Message&, const SampleMeta&)>;
  using Apply = std::function<void(Decoded&&)>;

  static std::unique_ptr<LoanReader> Create(Participant& participant, const TopicSpec& spec, Decode decode, Apply apply,
                                            std::string* error) {
    std::unique_ptr<LoanReader> r(new LoanReader(std::move(decode), std::move(apply)));
    if (!r->Init(participant, spec, eprosima::fastdds::dds::TypeSupport(new PubSubType()), error)) return nullptr;
    return r;
  }
  ~LoanReader() override { Close(); }

  /// Samples the writer overwrote while `decode` read them: a reader slower than the pool.
  int64_t overwritten() const { return overwritten_.load(); }

 private:
  LoanReader(Decode d, Apply a) : decode_(std::move(d)), apply_(std::move(a)) {}

  void TakeAvailable(eprosima::fastdds::dds::DataReader* reader) override {
    using eprosima::fastrtps::types::ReturnCode_t;
    for (;;) {
      // One sample per take: the loan of each is returned before the next is looked at.
      eprosima::fastdds::dds::LoanableSequence<Message> data;
      eprosima::fastdds::dds::SampleInfoSeq infos;
      if (reader->take(data, infos, 1) != ReturnCode_t::RETCODE_OK) return;
      std::optional<Decoded> decoded;
      bool torn = false;
      if (data.length() == 1 && infos[0].valid_data) {
        ++received_;
        meta_.writer = WriterIdOf(infos[0].publication_handle);
        try {
          decoded = decode_(data[0], meta_);
        } catch (...) {
          reader->return_loan(data, infos);  // a loan kept out would stop this reader's takes
          throw;                             // counted and logged by on_data_available
        }
        torn = !reader->is_sample_valid(&data[0], &infos[0]);
      }
      reader->return_loan(data, infos);
      if (torn) {
        ++overwritten_;
        ++lost_;
        continue;
      }
      if (decoded) apply_(std::move(*decoded));
    }
  }

  Decode decode_;
  Apply apply_;
  SampleMeta meta_;
  std::atomic<int64_t> overwritten_{0};
};

}  // namespace mnemo::dds
