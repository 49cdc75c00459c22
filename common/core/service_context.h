#pragma once
// What a service's DDS-free core needs of its process: the counters its health publishes, its
// logger, and rejections (counted, kept as the last error, logged at a bounded rate). The
// ServiceRuntime owns one and sends its last errors to the health publisher; a unit test makes its
// own and reads the counters and last_error() back.
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include <spdlog/spdlog.h>

#include "core/counters.h"
#include "core/rate_limited_log.h"

namespace mnemo {

class ServiceContext {
 public:
  /// `logger` nullptr: one that drops everything (tests).
  explicit ServiceContext(std::shared_ptr<spdlog::logger> logger = nullptr);

  Counters& counters() { return counters_; }
  spdlog::logger& log() { return *logger_; }

  /// A rejected input: counted under `counter` (and in "inputs_rejected"), kept as the last error,
  /// logged at most once a second (with the count of lines held back), long fields cut. `what`
  /// names the input ("frame 12 of robot_0"), `why` the reason.
  void Reject(const std::string& counter, const std::string& what, const std::string& why);
  /// The newest problem, as health reports it (thread-safe).
  void SetLastError(const std::string& text);
  std::string last_error() const;
  /// Also hands every last error to `sink` (the health publisher). Set before any thread uses this.
  void SetLastErrorSink(std::function<void(const std::string&)> sink) { sink_ = std::move(sink); }

 private:
  std::shared_ptr<spdlog::logger> logger_;
  Counters counters_;
  RateLimitedLog reject_log_;
  mutable std::mutex mutex_;
  std::string last_error_;
  std::function<void(const std::string&)> sink_;
};

}  // namespace mnemo
