#include "core/service_context.h"

#include <spdlog/sinks/null_sink.h>

namespace mnemo {

ServiceContext::ServiceContext(std::shared_ptr<spdlog::logger> logger) : logger_(std::move(logger)) {
  if (!logger_) logger_ = std::make_shared<spdlog::logger>("null", std::make_shared<spdlog::sinks::null_sink_mt>());
}

void ServiceContext::Reject(const std::string& counter, const std::string& what, const std::string& why) {
  counters_.Add("inputs_rejected");
  if (!counter.empty() && counter != "inputs_rejected") counters_.Add(counter);
  const std::string line = RateLimitedLog::Cut(what, 120) + ": " + RateLimitedLog::Cut(why, 200);
  SetLastError(line);
  reject_log_.Warn(*logger_, "rejected " + line);
}

void ServiceContext::SetLastError(const std::string& text) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_error_ = text;
  }
  if (sink_) sink_(text);
}

std::string ServiceContext::last_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_;
}

}  // namespace mnemo
