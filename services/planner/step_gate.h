#pragma once
// When the planner may plan the next step (no DDS). After a result, the memory must have
// applied it (its state names the action as the last one applied), consumed the step's frames,
// and the robot state must describe the world after it; at a task's start, the memory must have
// consumed the first view. Then every run of the same episode plans on the same inputs. A
// source that never catches up (no memory, a lost sample) is waited for at most a deadline;
// then the planner plans on what it has, and the timeout is counted.
#include <chrono>
#include <cstdint>
#include <string>

#include "core/memory_progress.h"

namespace mnemo::planner {

using mnemo::MemoryProgress;

/// What the newest robot state says.
struct RobotProgress {
  std::string episode;
  uint32_t sim_steps = 0;
  uint64_t last_frame_seq = 0;
};

/// What the newest privileged ground truth says (the demonstrator's oracle reads it).
struct TruthProgress {
  std::string episode;
  uint64_t frame_seq = 0;
};

class StepGate {
 public:
  using Clock = std::chrono::steady_clock;
  struct Expect {
    std::string episode;
    uint64_t frame_seq = 0;   ///< the memory must have consumed this frame
    std::string action_id;    ///< ...and applied this action's result ("" at a task's start)
    uint32_t sim_steps = 0;   ///< the robot state must be at least this far
    /// ...and the ground truth must describe the world at `frame_seq` (a demonstrator: its oracle
    /// comes on a topic of its own, in no fixed order with the result).
    bool truth = false;
  };
  enum class Verdict { kIdle, kWaiting, kReady, kTimedOut };

  void Arm(const Expect& expect, Clock::time_point deadline) {
    expect_ = expect;
    deadline_ = deadline;
    armed_ = true;
  }
  void Disarm() { armed_ = false; }
  bool armed() const { return armed_; }

  /// kReady or kTimedOut disarm the gate; kWaiting keeps it; kIdle when not armed.
  /// `memory`/`robot`/`truth` may be null (nothing received yet); `truth` is read only when the
  /// gate expects it.
  Verdict Check(const MemoryProgress* memory, const RobotProgress* robot, const TruthProgress* truth, Clock::time_point now);
  /// What is still missing, for the timeout's log line.
  std::string Missing(const MemoryProgress* memory, const RobotProgress* robot, const TruthProgress* truth) const;

 private:
  bool MemoryReady(const MemoryProgress* m) const;
  bool RobotReady(const RobotProgress* r) const;
  bool TruthReady(const TruthProgress* t) const;
  Expect expect_;
  Clock::time_point deadline_{};
  bool armed_ = false;
};

}  // namespace mnemo::planner
