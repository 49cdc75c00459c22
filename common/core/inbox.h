#pragma once
// Collects samples from a reader callback and lets a test wait, on a condition variable, for one
// that matches: waiting on delivery events, never on sleeps.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <vector>

namespace mnemo {

template <class T>
class Inbox {
 public:
  void Push(const T& t) {
    std::lock_guard<std::mutex> lock(m_);
    items_.push_back(t);
    cv_.notify_all();
  }
  /// The newest item satisfying `pred`, waiting up to `timeout` for one.
  template <class P>
  std::optional<T> WaitFor(P pred, std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    std::unique_lock<std::mutex> lock(m_);
    std::optional<T> found;
    cv_.wait_for(lock, timeout, [&] {
      for (auto it = items_.rbegin(); it != items_.rend(); ++it) {
        if (pred(*it)) {
          found = *it;
          return true;
        }
      }
      return false;
    });
    return found;
  }
  /// Waits until at least `n` items arrived.
  bool WaitForCount(size_t n, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, [&] { return items_.size() >= n; });
  }
  std::vector<T> Items() {
    std::lock_guard<std::mutex> lock(m_);
    return items_;
  }
  void Clear() {
    std::lock_guard<std::mutex> lock(m_);
    items_.clear();
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<T> items_;
};

}  // namespace mnemo
