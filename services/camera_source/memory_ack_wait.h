#pragma once
// A camera's back-pressure without DDS: the memory's acknowledgments (its state for this robot)
// come in on a reader thread, and the camera's worker waits on them until the memory has
// consumed a frame. A waiting episode assignment cuts a wait short: the step in flight (a stale
// one, if this robot hung) must not hold the new episode up.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>

#include "core/memory_progress.h"
#include "core/shutdown.h"

namespace mnemo::camera_source {

/// What the memory must have before frame `seq` goes out: all but `in_flight` of the earlier
/// frames consumed; the first `in_flight` frames of an episode (from `episode_first_seq`) need
/// only the memory to have the episode's map (M^0).
struct FrameSlot {
  uint64_t frame_seq = 0;
  bool any_frame = false;
};
inline FrameSlot SlotFor(uint64_t seq, uint64_t episode_first_seq, uint64_t in_flight) {
  const bool first = seq < episode_first_seq + in_flight;
  return {first ? 0 : seq - in_flight, first};
}

class MemoryAckWait {
 public:
  enum class Result { kAcked, kCut, kTimedOut };

  /// The memory's newest state for this robot. Thread-safe.
  void OnAck(const std::string& episode, uint64_t frame_seq) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ack_.episode = episode;
      ack_.frame_seq = frame_seq;
      ++acks_heard_;
    }
    cv_.notify_all();
  }
  /// Whether the memory's newest state says it consumed frame `frame_seq` of `episode`.
  bool Consumed(const std::string& episode, uint64_t frame_seq) {
    std::lock_guard<std::mutex> lock(mutex_);
    return acks_heard_ > 0 && MemoryHas(ack_, episode, frame_seq);
  }
  /// An assignment was received / taken up by the worker. Thread-safe.
  void AssignmentArrived() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++assignments_waiting_;
    }
    cv_.notify_all();
  }
  void AssignmentTaken() {
    std::lock_guard<std::mutex> lock(mutex_);
    --assignments_waiting_;
  }

  /// Until the memory has `episode` and has consumed `frame_seq` (with `any_frame`: only has the
  /// episode), an assignment waits, shutdown is asked, or `timeout` passes. `heard_nothing` is set
  /// when no acknowledgment at all came during the wait.
  Result Wait(const std::string& episode, uint64_t frame_seq, bool any_frame, std::chrono::milliseconds timeout,
              bool* heard_nothing) {
    std::unique_lock<std::mutex> lock(mutex_);
    const uint64_t before = acks_heard_;
    const bool ok = cv_.wait_for(lock, timeout, [&] {
      return ShutdownRequested() || assignments_waiting_ > 0 || MemoryHas(ack_, episode, frame_seq, "", any_frame);
    });
    *heard_nothing = acks_heard_ == before;
    if (!ok) return Result::kTimedOut;
    return assignments_waiting_ > 0 ? Result::kCut : Result::kAcked;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  MemoryProgress ack_;  // the memory's, for this robot (last_action_id unused)
  uint64_t acks_heard_ = 0;
  int assignments_waiting_ = 0;  // received, not yet taken up
};

}  // namespace mnemo::camera_source
