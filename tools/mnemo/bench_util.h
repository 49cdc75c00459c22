#pragma once
// Shared by the `mnemo bench` commands: summary statistics and seed ranges.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <numeric>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mnemo::tools {

/// Linear-interpolated percentile, p in [0, 1]; 0 for an empty sample.
inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(idx);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - lo);
}

/// {"p50", "p99", "max", "mean", "n"} of a sample.
inline nlohmann::json Summary(const std::vector<double>& v) {
  const double mean = v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  return {{"p50", Percentile(v, 0.5)}, {"p99", Percentile(v, 0.99)},
          {"max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())}, {"mean", mean}, {"n", v.size()}};
}

/// "A-B" (inclusive) or "A"; false on anything else or B < A.
inline bool ParseSeedRange(const std::string& s, uint64_t* first, uint64_t* last) {
  try {
    const auto dash = s.find('-');
    size_t used = 0;
    *first = std::stoull(s.substr(0, dash), &used);
    if (dash == std::string::npos) {
      *last = *first;
      return used == s.size();
    }
    *last = std::stoull(s.substr(dash + 1), &used);
    return used == s.size() - dash - 1 && *last >= *first;
  } catch (const std::exception&) {
    return false;
  }
}

/// Milliseconds a call takes.
template <class F>
double TimeMs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mnemo::tools
