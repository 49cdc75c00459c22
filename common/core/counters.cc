#include "core/counters.h"

namespace mnemo {

std::atomic<int64_t>& Counters::Get(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& [n, v] : values_) {
    if (n == name) return v;
  }
  values_.emplace_back(std::piecewise_construct, std::forward_as_tuple(name), std::forward_as_tuple(0));
  return values_.back().second;
}

std::vector<std::pair<std::string, int64_t>> Counters::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::pair<std::string, int64_t>> out;
  out.reserve(values_.size());
  for (const auto& [n, v] : values_) out.emplace_back(n, v.load());
  return out;
}

}  // namespace mnemo
