#pragma once
// The inbox and worker loop every service node runs: reader callbacks only Push() (they never
// block on a slow input), and one thread takes the inputs in arrival order, so a robot's inputs are
// never reordered and a service's state needs no lock. An input that throws is handed to `failed`
// (the node counts it as a rejection) and the loop goes on: one bad input never takes a service
// down.
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <utility>

#include "core/shutdown.h"

namespace mnemo {

template <class Input>
class WorkQueue {
 public:
  /// Inputs `counts` says are bounded (frames) may wait at most `max` at a time: past that the
  /// oldest of them goes to `dropped` (called under the queue's lock: count and log only) and
  /// leaves, so a live source that outruns the worker keeps its newest inputs.
  void Bound(size_t max, std::function<bool(const Input&)> counts, std::function<void(const Input&)> dropped) {
    max_bounded_ = max;
    counts_ = std::move(counts);
    dropped_ = std::move(dropped);
  }

  /// Thread-safe.
  void Push(Input in) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (counts_ && counts_(in)) {
        if (bounded_ >= max_bounded_) {
          for (auto it = queue_.begin(); it != queue_.end(); ++it) {
            if (!counts_(*it)) continue;
            dropped_(*it);
            queue_.erase(it);
            --bounded_;
            break;
          }
        }
        ++bounded_;
      }
      queue_.push_back(std::move(in));
    }
    cv_.notify_one();
  }

  /// Until ShutdownRequested(): each input through `handle`, one at a time, in order. `idle` (the
  /// node's timers: waits that ran out) runs whenever the queue is empty, and at least every
  /// `period` under load.
  void Run(const std::function<void(Input&)>& handle, const std::function<void()>& idle,
           const std::function<void(const std::exception&)>& failed,
           std::chrono::milliseconds period = std::chrono::milliseconds(100)) {
    auto last_idle = std::chrono::steady_clock::now();
    while (!ShutdownRequested()) {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_for(lock, period, [this] { return !queue_.empty(); });
      const auto now = std::chrono::steady_clock::now();
      if (queue_.empty() || now - last_idle >= period) {
        lock.unlock();
        last_idle = now;
        Guarded([&] { idle(); }, failed);
        continue;
      }
      Input in = std::move(queue_.front());
      queue_.pop_front();
      if (counts_ && counts_(in)) --bounded_;
      lock.unlock();
      Guarded([&] { handle(in); }, failed);
    }
  }

 private:
  template <class F>
  static void Guarded(F f, const std::function<void(const std::exception&)>& failed) {
    try {
      f();
    } catch (const std::exception& e) {
      failed(e);
    }
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Input> queue_;
  size_t bounded_ = 0;
  size_t max_bounded_ = 0;
  std::function<bool(const Input&)> counts_;
  std::function<void(const Input&)> dropped_;
};

}  // namespace mnemo
