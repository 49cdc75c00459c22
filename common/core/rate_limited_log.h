#pragma once
// A warning that may repeat at input rate (a rejected sample, a dropped frame) is logged at most
// once per period; the lines it held back are counted into the next one, so none vanishes
// without a trace. Long messages are cut: a hostile 1 MB field must not become a 1 MB log line.
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include <spdlog/spdlog.h>

namespace mnemo {

class RateLimitedLog {
 public:
  explicit RateLimitedLog(std::chrono::milliseconds period = std::chrono::seconds(1), size_t max_chars = 300)
      : period_(period), max_chars_(max_chars) {}

  /// Logs `message` at warn level unless one went out less than `period` ago. Thread-safe.
  void Warn(spdlog::logger& log, const std::string& message) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (logged_once_ && now - last_ < period_) {
      ++suppressed_;
      return;
    }
    const std::string text = Cut(message, max_chars_);
    if (suppressed_ > 0) {
      log.warn("{} (and {} more like it since the last line)", text, suppressed_);
    } else {
      log.warn("{}", text);
    }
    suppressed_ = 0;
    last_ = now;
    logged_once_ = true;
  }
  uint64_t suppressed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return suppressed_;
  }

  /// `s` cut to `max` characters, with how much was cut.
  static std::string Cut(const std::string& s, size_t max) {
    if (s.size() <= max) return s;
    return s.substr(0, max) + "... (" + std::to_string(s.size() - max) + " more bytes)";
  }

 private:
  const std::chrono::milliseconds period_;
  const size_t max_chars_;
  mutable std::mutex mutex_;
  std::chrono::steady_clock::time_point last_{};
  bool logged_once_ = false;
  uint64_t suppressed_ = 0;
};

}  // namespace mnemo
