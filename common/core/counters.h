#pragma once
// Named monotonic counters a service reports in its health sample (received, rejected, ...).
// Thread-safe; a counter's address is stable once created, so hot paths keep the reference.
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace mnemo {

class Counters {
 public:
  /// The counter `name`, created at 0 on first use.
  std::atomic<int64_t>& Get(const std::string& name);
  /// Adds `delta` to `name`.
  void Add(const std::string& name, int64_t delta = 1) { Get(name) += delta; }
  /// Current values in creation order.
  std::vector<std::pair<std::string, int64_t>> Snapshot() const;

 private:
  mutable std::mutex mutex_;
  // deque: elements never move, so references returned by Get() stay valid.
  std::deque<std::pair<std::string, std::atomic<int64_t>>> values_;
};

}  // namespace mnemo
