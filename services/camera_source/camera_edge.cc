#include "camera_edge.h"

#include <algorithm>
#include <vector>

#include "camera_source_msg.h"
#include "dds/plain_frame.h"
#include "dds/topics.h"

namespace mnemo::camera_source {
namespace {
// How long a memory wait goes before frames a newly matched reader missed are sent again.
constexpr std::chrono::milliseconds kResendAfter{500};
}  // namespace

std::unique_ptr<CameraEdge> CameraEdge::Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                               bool backpressure, std::string* error) {
  std::unique_ptr<CameraEdge> e(new CameraEdge(config, runtime));
  if (!e->Init(backpressure, error)) return nullptr;
  return e;
}

CameraEdge::~CameraEdge() { memory_acks_.reset(); }

bool CameraEdge::Init(bool backpressure, std::string* error) {
  auto& p = rt_.participant();
  using namespace dds::topics;
  if (config_.publish_raw() && !(frames_ = dds::Writer<msg::FramePubSubType>::Create(p, kFrames, error))) return false;
  if (config_.publish_lent() && !(lent_ = dds::Writer<msg::PlainFramePubSubType>::Create(p, kLentFrames, error))) return false;
  if (config_.publish_compressed() &&
      !(compressed_ = dds::Writer<msg::CompressedFramePubSubType>::Create(p, kCompressedFrames, error))) {
    return false;
  }
  if (!(robot_state_ = dds::Writer<msg::RobotStatePubSubType>::Create(p, kRobotState, error))) return false;
  // Every backend announces its episode with a static map (an empty one without a prior layout).
  if (!(static_map_ = dds::Writer<msg::StaticMapPubSubType>::Create(p, kStaticMap, error))) return false;
  const bool ros2_camera = config_.backend() == config::CameraSourceConfig::ROS2;
  if (p.ros2() &&
      !(frame_mirror_ = ros2::FrameMirror::Create(p, config_.robot_id(), {!ros2_camera}, &rt_.counters(), error))) {
    return false;
  }
  if (!backpressure || (!frames_ && !lent_)) return true;
  const std::string me = config_.robot_id();
  // The memory's state is its acknowledgment: which episode it has and which frame it consumed.
  memory_acks_ = rt_.SubscribeWithMeta<msg::MemoryStatePubSubType>(kMemoryState,
      [this, me](const msg::MemoryState& m, const dds::SampleMeta& meta) {
        if (m.robot_id() != me) return;
        // Only the memory that serves this robot acknowledges its frames.
        if (!rt_.Owns(ack_owners_, ack_reader_, kMemoryState.name, me, meta.writer)) return;
        rt_.counters().Add("memory_acks");
        acks_.OnAck(m.episode_id(), m.frame_seq());
      },
      error);
  if (!memory_acks_) return false;
  ack_reader_ = memory_acks_.get();
  return true;
}

bool CameraEdge::WaitForMemory(const std::string& episode, uint64_t frame_seq, bool any_frame) {
  if (!memory_acks_ || memory_acks_->matched() == 0) return true;  // no memory serves this robot
  const double timeout_s = config_.sim().memory_ack_timeout_s();
  // In slices: between them, frames a newly matched memory missed go out again. An ack comes
  // within milliseconds, so a healthy run never reaches a slice's end.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  bool heard_nothing = true;
  MemoryAckWait::Result result;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    bool heard_nothing_now = false;
    result = acks_.Wait(episode, frame_seq, any_frame, std::clamp(left, std::chrono::milliseconds(0), kResendAfter),
                        &heard_nothing_now);
    heard_nothing = heard_nothing && heard_nothing_now;
    if (result != MemoryAckWait::Result::kTimedOut || left <= kResendAfter) break;
    SendAgainWhatANewReaderMissed(episode);
  }
  if (result == MemoryAckWait::Result::kCut) {
    rt_.counters().Add("memory_waits_cut_by_assignment");
    return false;
  }
  if (result == MemoryAckWait::Result::kTimedOut) {
    rt_.counters().Add("memory_ack_timeouts");
    ack_log_.Warn(rt_.log(), "memory did not consume frame " + std::to_string(frame_seq) + " of " + episode + " within " +
                                 std::to_string(timeout_s) + " s; going on");
    silent_waits_ = heard_nothing ? silent_waits_ + 1 : 0;
  } else {
    silent_waits_ = 0;
  }
  if (silent_waits_ >= 2 && RawReadersMatched() > 0) {
    silent_waits_ = 0;
    ResetFramesWriter("the memory was silent through two waits of " + std::to_string(timeout_s) + " s");
  }
  return result == MemoryAckWait::Result::kAcked;
}

bool CameraEdge::ResetFramesWriter(const std::string& why) {
  // Fast DDS 2.9.1's data-sharing writer can stop delivering for good after a reader's process
  // was SIGKILLed: writes fail (why inside Fast DDS is not isolated) or reach nobody
  // (docs/known-issues.md, "Restarts after SIGKILL"). A new writer is a new pool; the readers
  // match it as a new endpoint.
  rt_.counters().Add("frame_writer_resets");
  rt_.log().warn("re-creating the raw-frame writers ({} reader(s) matched): {}", RawReadersMatched(), why);
  // The readers had the old writer; a frame written before they match the new one is lost.
  auto recreate = [this](auto& writer, const dds::TopicSpec& topic) {
    if (!writer) return true;
    const size_t readers = writer->matched();
    writer.reset();
    std::string error;
    writer = std::remove_reference_t<decltype(*writer)>::Create(rt_.participant(), topic, &error);
    if (!writer) {
      rt_.counters().Add("frame_writer_failures");
      rt_.log().error("re-creating the writer of {}: {}", topic.name, error);
      return false;
    }
    if (readers > 0) writer->WaitForMatched(readers, std::chrono::seconds(5));
    return true;
  };
  const bool copied = recreate(frames_, dds::topics::kFrames);
  const bool lent = recreate(lent_, dds::topics::kLentFrames);
  return copied && lent;
}

uint64_t CameraEdge::RawReadersMatchedTotal() const {
  return (frames_ ? frames_->readers_matched_total() : 0) + (lent_ ? lent_->readers_matched_total() : 0);
}

bool CameraEdge::CopiedFrameNeeded() const {
  if (!frames_ || frames_->matched() == 0) return false;
  if (!lent_) return true;
  // A reader's id is its participant's GUID prefix (24 hex digits), then its entity id.
  constexpr size_t kPrefix = 24;
  const auto lent_readers = lent_->matched_readers();
  for (const auto& r : frames_->matched_readers()) {
    const bool same_participant = std::any_of(lent_readers.begin(), lent_readers.end(), [&](const std::string& l) {
      return l.compare(0, kPrefix, r, 0, kPrefix) == 0;
    });
    if (!same_participant) return true;
  }
  return false;
}

bool CameraEdge::WriteRaw(const msg::Frame& m) {
  bool ok = true;
  try {
    // Nobody on the lent topic: no slot is filled (a volatile frame written to no reader is gone).
    if (lent_ && lent_->matched() > 0) {
      std::string why;
      auto loan = lent_->Borrow(&why);
      if (loan && !dds::FillPlainFrame(m, &*loan, &why)) loan = {};  // a Frame within its IDL bounds always fits
      if (!loan || !lent_->Publish(std::move(loan))) {
        ok = false;
        rt_.counters().Add("frames_not_lent");
        lend_log_.Warn(rt_.log(), "frame " + std::to_string(m.seq()) + " was not lent: " + (why.empty() ? "the writer refused it" : why));
      }
    }
    if (CopiedFrameNeeded()) ok = frames_->Write(m) && ok;
  } catch (const std::exception& e) {
    // Fast DDS's data-sharing writer locks a mutex in each local reader's shared memory, with a
    // timeout: a reader's process stopped or killed while holding it makes the write throw
    // (boost::interprocess, "Interprocess mutex timeout when locking"). A failed write, so the
    // caller re-creates the writers, rather than an input rejected with the writers kept.
    rt_.counters().Add("frame_write_exceptions");
    lend_log_.Warn(rt_.log(), "writing frame " + std::to_string(m.seq()) + " threw: " + e.what());
    return false;
  }
  return ok;
}

void CameraEdge::SendAgainWhatANewReaderMissed(const std::string& episode) {
  if (!frames_ && !lent_) return;
  const uint64_t matched_total = RawReadersMatchedTotal();
  std::vector<SentFrame*> missed;
  for (auto& s : sent_) {
    if (s.used && s.episode == episode && s.readers_matched_before != matched_total && !acks_.Consumed(episode, s.seq)) {
      missed.push_back(&s);
    }
  }
  if (missed.empty()) return;
  std::sort(missed.begin(), missed.end(), [](const SentFrame* a, const SentFrame* b) { return a->seq < b->seq; });
  // A memory that got one already drops the copy (it counts frames_duplicate).
  for (SentFrame* s : missed) {
    s->readers_matched_before = matched_total;
    if (WriteRaw(s->msg)) rt_.counters().Add("frames_sent_again");
  }
  rt_.log().info("a frames reader matched after frames {} to {} of {} went out unconsumed; sent them again", missed.front()->seq,
                 missed.back()->seq, episode);
}

void CameraEdge::PublishFrame(const SimFrame& f, const std::string& episode) {
  rt_.counters().Add("frames");
  // A frame written while no reader is matched reaches nobody; it is not lost between camera
  // and memory (there is no memory yet, e.g. the view at start-up), but it is counted.
  const bool raw = frames_ || lent_;
  if (raw && RawReadersMatched() == 0) rt_.counters().Add("frames_without_reader");
  const msg::CameraIntrinsics k = IntrinsicsOf(f);
  const msg::Time stamp = StampOf(f);
  if (raw || (frame_mirror_ && frame_mirror_->AnyReader())) {
    SentFrame& sent = sent_[next_sent_++ % sent_.size()];
    auto& m = sent.msg;  // kept: its buffers are reused
    FillFrame(f, config_.robot_id(), episode.substr(0, 63), stamp, k, &m);
    sent.episode = episode;
    sent.seq = f.seq;
    sent.readers_matched_before = RawReadersMatchedTotal();
    sent.used = raw;
    if (raw && !WriteRaw(m)) {
      rt_.counters().Add("frames_not_written");
      if (ResetFramesWriter("writing frame " + std::to_string(f.seq) + " failed") && !WriteRaw(m)) {
        rt_.counters().Add("frames_not_written_after_reset");
      }
    }
    if (frame_mirror_) frame_mirror_->OnFrame(m);  // after the memory's frame: it must not wait for them
  }
  if (compressed_) {
    msg::CompressedFrame c;
    std::string error;
    if (!CompressFrame(f, config_.robot_id(), episode, stamp, k, config_.jpeg_quality(), &c, &error)) {
      rt_.Reject("inputs_rejected", "frame " + std::to_string(f.seq), error);
    } else {
      compressed_->Write(c);
    }
  }
}

}  // namespace mnemo::camera_source
