#pragma once
// Whether this process was stopped (SIGSTOP, a frozen host or VM) for longer than its DDS lease.
// Its peers dropped it meanwhile, and Fast DDS 2.9 does not always match a participant again when
// it resumes: a collector, and a planner, heard nothing after a 30 s stop. A process that finds
// itself stalled so asks for shutdown and exits non-zero, and its launcher (mnemo, systemd's
// on-failure, a pod) starts it again as a new participant, which peers match like any restart;
// what it had is resumed from disk or from the topics' history.
//
// A thread of its own wakes every 200 ms and measures its own gap: only a stop of the whole
// process makes that gap long, not a long step of the service (a slow model server's reply).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "core/service_context.h"
#include "core/shutdown.h"

namespace mnemo {

class StallWatch {
 public:
  /// `lease_s`: the participant's lease (LeaseDurationS). Not below 3 s: a loaded machine (a
  /// sanitizer build, -j2) can hold a thread for a second, and short leases are the tests' own.
  /// `ctx` must outlive the watch.
  StallWatch(double lease_s, ServiceContext& ctx) : limit_s_(std::max(3.0, lease_s)), ctx_(ctx), thread_([this] { Watch(); }) {}
  ~StallWatch() {
    done_ = true;
    thread_.join();
  }
  StallWatch(const StallWatch&) = delete;
  StallWatch& operator=(const StallWatch&) = delete;

  /// True once the process was found stalled past its lease (counted as stalls_past_lease,
  /// logged, shutdown requested): the service exits with kExitFailure to be restarted.
  bool stalled() const { return stalled_; }

 private:
  void Watch() {
    auto last = std::chrono::steady_clock::now();
    while (!done_ && !WaitForShutdown(std::chrono::milliseconds(200))) {
      const auto now = std::chrono::steady_clock::now();
      const double away_s = std::chrono::duration<double>(now - last).count();
      last = now;
      if (away_s <= limit_s_) continue;
      ctx_.counters().Add("stalls_past_lease");
      ctx_.log().warn("this process was stopped for {:.1f} s, longer than its lease ({:.1f} s, 3 s at least): its "
                      "peers dropped it; exiting to be restarted as a new participant", away_s, limit_s_);
      stalled_ = true;
      RequestShutdown();
      return;
    }
  }

  const double limit_s_;
  ServiceContext& ctx_;
  std::atomic<bool> done_{false}, stalled_{false};
  std::thread thread_;  // last: starts once the rest is made
};

}  // namespace mnemo
