#include "camera_edge.h"

#include <algorithm>
#include <vector>

#include "camera_source_msg.h"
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
  if (!backpressure || !frames_) return true;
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
  if (silent_waits_ >= 2 && frames_ && frames_->matched() > 0) {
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
  const size_t readers = frames_ ? frames_->matched() : 0;
  rt_.counters().Add("frame_writer_resets");
  rt_.log().warn("re-creating the frames writer ({} reader(s) matched): {}", readers, why);
  frames_.reset();
  std::string error;
  frames_ = dds::Writer<msg::FramePubSubType>::Create(rt_.participant(), dds::topics::kFrames, &error);
  if (!frames_) {
    rt_.counters().Add("frame_writer_failures");
    rt_.log().error("re-creating the frames writer: {}", error);
    return false;
  }
  // The readers had the old writer; a frame written before they match the new one is lost.
  if (readers > 0) frames_->WaitForMatched(readers, std::chrono::seconds(5));
  return true;
}

void CameraEdge::SendAgainWhatANewReaderMissed(const std::string& episode) {
  if (!frames_) return;
  const uint64_t matched_total = frames_->readers_matched_total();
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
    if (frames_->Write(s->msg)) rt_.counters().Add("frames_sent_again");
  }
  rt_.log().info("a frames reader matched after frames {} to {} of {} went out unconsumed; sent them again", missed.front()->seq,
                 missed.back()->seq, episode);
}

void CameraEdge::PublishFrame(const SimFrame& f, const std::string& episode) {
  rt_.counters().Add("frames");
  // A frame written while no reader is matched reaches nobody; it is not lost between camera
  // and memory (there is no memory yet, e.g. the view at start-up), but it is counted.
  if (frames_ && frames_->matched() == 0) rt_.counters().Add("frames_without_reader");
  const msg::CameraIntrinsics k = IntrinsicsOf(f);
  const msg::Time stamp = StampOf(f);
  if (frames_ || (frame_mirror_ && frame_mirror_->AnyReader())) {
    SentFrame& sent = sent_[next_sent_++ % sent_.size()];
    auto& m = sent.msg;  // kept: its buffers are reused
    FillFrame(f, config_.robot_id(), episode.substr(0, 63), stamp, k, &m);
    sent.episode = episode;
    sent.seq = f.seq;
    sent.readers_matched_before = frames_ ? frames_->readers_matched_total() : 0;
    sent.used = frames_ != nullptr;
    if (frames_ && !frames_->Write(m)) {
      rt_.counters().Add("frames_not_written");
      if (ResetFramesWriter("writing frame " + std::to_string(f.seq) + " failed") && !frames_->Write(m)) {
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
