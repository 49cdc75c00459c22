#include "dds/endpoint.h"

#include <spdlog/spdlog.h>

namespace mnemo::dds {

using eprosima::fastdds::dds::StatusMask;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
// Waits on `cv` until `matched >= count`, in wall time.
bool WaitMatched(std::mutex& m, std::condition_variable& cv, const size_t& matched, size_t count,
                 std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(m);
  return cv.wait_for(lock, timeout, [&] { return matched >= count; });
}
// With security on, the usual reason an endpoint is refused is the identity's permissions.
std::string SecurityHint(const Participant& p, const char* verb) {
  if (p.options().security_keystore.empty()) return "";
  return ": with security on, identity '" + p.options().security_identity + "' may not " + verb +
         " it (its permissions.xml in keystore '" + p.options().security_keystore + "')";
}
}  // namespace

bool WriterBase::Init(Participant& participant, const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                      std::string* error) {
  participant_ = &participant;
  spec_ = spec;
  if (participant.declared() && !MayUse(*participant.declared(), spec, true, error)) return false;
  auto* topic = participant.GetTopic(spec, type, error);
  if (!topic) return false;
  auto qos = participant.WriterQos(spec.qos);
  participant.AdaptForRos2(spec, &qos);
  writer_ = participant.PublisherFor(spec)->create_datawriter(topic, qos, this, StatusMask::publication_matched());
  if (!writer_) {
    *error = "could not create a writer on " + std::string(spec.name) + " (QoS profile " +
             std::string(WriterProfile(spec.qos)) + ")" + SecurityHint(participant, "publish");
    return false;
  }
  if (spec.name != topics::kTypes.name) participant.AnnounceType(participant.DdsTypeName(spec));
  return true;
}

WriterBase::~WriterBase() {
  if (writer_) participant_->PublisherFor(spec_)->delete_datawriter(writer_);
}

void WriterBase::on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                                        const eprosima::fastdds::dds::PublicationMatchedStatus& status) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    matched_ = static_cast<size_t>(status.current_count);
    if (status.current_count_change > 0) readers_matched_total_ += static_cast<uint64_t>(status.current_count_change);
    const std::string reader = WriterIdOf(status.last_subscription_handle);
    if (status.current_count_change > 0) matched_readers_.insert(reader);
    if (status.current_count_change < 0) matched_readers_.erase(reader);
  }
  cv_.notify_all();
}

std::vector<std::string> WriterBase::matched_readers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {matched_readers_.begin(), matched_readers_.end()};
}

bool WriterBase::WaitForMatched(size_t count, std::chrono::milliseconds timeout) {
  return WaitMatched(mutex_, cv_, matched_, count, timeout);
}

bool WriterBase::WaitForMatchedAtMost(size_t count, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return matched_ <= count; });
}

size_t WriterBase::matched() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return matched_;
}

bool WriterBase::WaitForAcknowledgments(std::chrono::milliseconds timeout) {
  eprosima::fastrtps::Duration_t d(static_cast<double>(timeout.count()) / 1000.0);
  return writer_->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
}

bool WriterBase::DisposeRaw(void* sample) {
  // An unkeyed topic (ROS 2 mode) has no instance to dispose: its readers keep the last samples of
  // its history; they ignore what belongs to an episode that is not current.
  if (!writer_->get_type()->m_isGetKeyDefined) return true;
  return writer_->dispose(sample, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown) == ReturnCode_t::RETCODE_OK;
}

void* WriterBase::LoanRaw(std::string* why) {
  void* sample = nullptr;
  const ReturnCode_t rc = writer_->loan_sample(sample);
  if (rc == ReturnCode_t::RETCODE_OK) return sample;
  if (rc == ReturnCode_t::RETCODE_ILLEGAL_OPERATION) {
    *why = "type " + std::string(spec_.type) + " is not plain: it cannot be lent";
  } else if (rc == ReturnCode_t::RETCODE_OUT_OF_RESOURCES) {
    *why = "the writer's pool on " + std::string(spec_.name) + " is exhausted (every slot lent or unacknowledged)";
  } else {
    *why = "loan_sample on " + std::string(spec_.name) + " failed (code " + std::to_string(rc()) + ")";
  }
  return nullptr;
}

void WriterBase::DiscardLoanRaw(void* sample) { writer_->discard_loan(sample); }

bool ReaderBase::Init(Participant& participant, const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                      std::string* error, const eprosima::fastdds::dds::DataReaderQos* qos) {
  participant_ = &participant;
  spec_ = spec;
  if (participant.declared() && !MayUse(*participant.declared(), spec, false, error)) return false;
  auto* topic = participant.GetTopic(spec, type, error);
  if (!topic) return false;
  const StatusMask mask = StatusMask::data_available() << StatusMask::subscription_matched()
                          << StatusMask::sample_lost() << StatusMask::sample_rejected();
  auto reader_qos = qos ? *qos : participant.ReaderQos(spec.qos);
  participant.AdaptForRos2(spec, &reader_qos);
  reader_ = participant.SubscriberFor(spec)->create_datareader(topic, reader_qos, this, mask);
  if (!reader_) {
    *error = "could not create a reader on " + std::string(spec.name) + " (QoS profile " +
             std::string(ReaderProfile(spec.qos)) + ")" + SecurityHint(participant, "subscribe to");
    return false;
  }
  return true;
}

void ReaderBase::Close() {
  if (!reader_) return;
  reader_->set_listener(nullptr);
  { std::lock_guard<std::mutex> wait_for_callback(callback_mutex_); }
  participant_->SubscriberFor(spec_)->delete_datareader(reader_);
  reader_ = nullptr;
}

ReaderBase::~ReaderBase() { Close(); }

void ReaderBase::on_data_available(eprosima::fastdds::dds::DataReader* reader) {
  std::lock_guard<std::mutex> lock(callback_mutex_);
  try {
    TakeAvailable(reader);
  } catch (const std::exception& e) {
    // A callback must never take the listener thread down; count and log it.
    ++lost_;
    spdlog::error("reader {}: callback threw: {}", spec_.name, e.what());
  }
}

void ReaderBase::on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                         const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    matched_ = static_cast<size_t>(status.current_count);
    // Which writers are matched (Fast DDS 2.9 has no get_matched_publications): ownership of
    // per-robot state passes on when its owner's writer is gone.
    const std::string writer = WriterIdOf(status.last_publication_handle);
    if (status.current_count_change > 0) {
      matched_writers_.insert(writer);
      ++writers_matched_total_;
    }
    if (status.current_count_change < 0) matched_writers_.erase(writer);
  }
  cv_.notify_all();
}

bool ReaderBase::WriterMatched(const std::string& writer) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return matched_writers_.count(writer) > 0;
}

std::string WriterIdOf(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(32);
  for (int k = 0; k < 16; ++k) {
    out.push_back(kHex[handle.value[k] >> 4]);
    out.push_back(kHex[handle.value[k] & 0xf]);
  }
  return out;
}

void ReaderBase::on_sample_lost(eprosima::fastdds::dds::DataReader*,
                                const eprosima::fastdds::dds::SampleLostStatus& status) {
  lost_ += status.total_count_change;
}

void ReaderBase::on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::SampleRejectedStatus& status) {
  lost_ += status.total_count_change;
}

bool ReaderBase::WaitForMatched(size_t count, std::chrono::milliseconds timeout) {
  return WaitMatched(mutex_, cv_, matched_, count, timeout);
}

size_t ReaderBase::matched() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return matched_;
}

}  // namespace mnemo::dds
