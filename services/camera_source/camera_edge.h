#pragma once
// What every camera_source backend (sim, replay, ROS2) publishes and waits on, at the DDS edge:
// frames (raw, compressed, and in ROS 2 mode as sensor_msgs), robot state, the episode's static
// map, and the memory's acknowledgments for back-pressure.
#include <array>
#include <atomic>
#include <chrono>
#include <memory>
#include <string>

#include "core/ownership.h"
#include "core/rate_limited_log.h"
#include "dds/endpoint.h"
#include "memory_ack_wait.h"
#include "mnemo/config/camera_source.pb.h"
#include "mnemo/msg/memoryPubSubTypes.h"
#include "mnemo/msg/plain_framePubSubTypes.h"
#include "mnemo/msg/sensorPubSubTypes.h"
#include "mnemo/msg/worldPubSubTypes.h"
#include "ros2/mirrors.h"
#include "service/service_runtime.h"
#include "sim_source.h"

namespace mnemo::camera_source {

class CameraEdge {
 public:
  /// The writers `config` asks for; with `backpressure`, the memory's acknowledgments too.
  /// `runtime` outlives the edge.
  static std::unique_ptr<CameraEdge> Create(const config::CameraSourceConfig& config, ServiceRuntime& runtime,
                                            bool backpressure, std::string* error);
  /// The acknowledgments' reader goes first: its callback uses the rest.
  ~CameraEdge();

  /// `f` as a raw frame, lent and copied (a writer that refuses it is re-created once),
  /// compressed, and on the ROS 2 mirror, of episode `episode`.
  void PublishFrame(const SimFrame& f, const std::string& episode);
  void PublishRobotState(const msg::RobotState& s) { robot_state_->Write(s); }
  void PublishMap(const msg::StaticMap& m) { static_map_->Write(m); }

  /// Back-pressure: waits until the memory serving this robot has `episode` and has consumed
  /// `frame_seq` (with `any_frame`, only has the episode). True at once without back-pressure or
  /// when no memory is matched; false when an assignment cut it short, or (counted and logged)
  /// after sim.memory_ack_timeout_s. Two silent timeouts in a row re-create the frames writer.
  bool WaitForMemory(const std::string& episode, uint64_t frame_seq, bool any_frame);
  bool backpressure() const { return memory_acks_ != nullptr; }
  MemoryAckWait& acks() { return acks_; }

  /// Raw-frame readers matched now (0 without a raw writer).
  size_t frame_readers() const { return frames_ ? frames_->matched() : 0; }
  /// Waits up to `timeout` for `n` raw-frame readers; false when fewer matched (or no raw writer).
  bool WaitForFrameReaders(size_t n, std::chrono::milliseconds timeout) {
    return frames_ && frames_->WaitForMatched(n, timeout);
  }
  bool publishes_raw() const { return frames_ != nullptr; }

 private:
  CameraEdge(const config::CameraSourceConfig& config, ServiceRuntime& runtime) : config_(config), rt_(runtime) {}
  bool Init(bool backpressure, std::string* error);
  /// Replaces the raw-frame writers (counted as frame_writer_resets, logged with `why`) and waits
  /// up to 5 s for the readers the old ones had. False when a new writer could not be made.
  bool ResetFramesWriter(const std::string& why);
  /// Writes `m` lent (a sample of the lent writer's pool, filled in place) and, when a reader
  /// needs it, copied; false when a writer refused it.
  bool WriteRaw(const msg::Frame& m);
  /// Whether a copied frame would reach anyone the lent one does not: a reader of the copied
  /// topic in a participant with no reader of the lent one (the detector, DDS tools, another
  /// vendor). The memory reads both topics and is sent only the lent frame.
  bool CopiedFrameNeeded() const;
  /// Raw-frame readers matched so far on both writers (readers_matched_total).
  uint64_t RawReadersMatchedTotal() const;
  size_t RawReadersMatched() const { return (frames_ ? frames_->matched() : 0) + (lent_ ? lent_->matched() : 0); }
  /// Writes again the frames of `episode` the memory has not consumed that went out before a
  /// frames reader matched: a memory restarted mid-step (its frames reader is new) never got
  /// them, and would otherwise be waited for until sim.memory_ack_timeout_s.
  void SendAgainWhatANewReaderMissed(const std::string& episode);

  const config::CameraSourceConfig& config_;
  ServiceRuntime& rt_;
  std::unique_ptr<dds::Writer<msg::FramePubSubType>> frames_;  // worker thread; re-created by ResetFramesWriter
  std::unique_ptr<dds::Writer<msg::PlainFramePubSubType>> lent_;  // the same frames, lent; likewise
  std::unique_ptr<dds::Writer<msg::CompressedFramePubSubType>> compressed_;
  std::unique_ptr<dds::Writer<msg::RobotStatePubSubType>> robot_state_;
  std::unique_ptr<dds::Writer<msg::StaticMapPubSubType>> static_map_;
  std::unique_ptr<ros2::FrameMirror> frame_mirror_;  // ROS 2 mode: images, camera info, tf, detections
  std::unique_ptr<dds::Reader<msg::MemoryStatePubSubType>> memory_acks_;
  // The raw frames last written (worker thread), their buffers reused frame after frame: a few
  // megabytes. Frames in flight are at most sim.frames_in_flight + 1, fewer than these. A lent
  // frame is gone once written (its slot is the writer's), so this copy is what is sent again.
  struct SentFrame {
    msg::Frame msg;
    std::string episode;
    uint64_t seq = 0;
    uint64_t readers_matched_before = 0;  // RawReadersMatchedTotal() when it was written
    bool used = false;
  };
  std::array<SentFrame, 4> sent_;
  size_t next_sent_ = 0;
  MemoryAckWait acks_;
  int silent_waits_ = 0;  // consecutive memory waits that timed out with no state heard (worker thread)
  RateLimitedLog ack_log_;
  RateLimitedLog lend_log_;
  Ownership ack_owners_;  // touched only by memory_acks_' callback
  std::atomic<const dds::ReaderBase*> ack_reader_{nullptr};
};

}  // namespace mnemo::camera_source
