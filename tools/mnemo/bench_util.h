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

/// Seeds a command takes at most, and the largest seed: loops over seeds count, never wrap.
constexpr uint64_t kMaxSeeds = 1000000;
constexpr uint64_t kMaxSeed = (1ull << 62);

/// "A-B" (inclusive) or "A" with plain digits, B >= A, B <= kMaxSeed and at most kMaxSeeds
/// seeds; false on anything else.
inline bool ParseSeedRange(const std::string& s, uint64_t* first, uint64_t* last) {
  const auto dash = s.find('-');
  auto digits = [](const std::string& d) {
    return !d.empty() && d.size() <= 19 && std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  const std::string a = s.substr(0, dash), b = dash == std::string::npos ? a : s.substr(dash + 1);
  if (!digits(a) || !digits(b)) return false;
  *first = std::stoull(a);
  *last = std::stoull(b);
  return *last >= *first && *last <= kMaxSeed && *last - *first < kMaxSeeds;
}

/// 95% percentile-bootstrap interval of the mean of `v` ({lo, hi}); deterministic (fixed seed).
std::pair<double, double> BootstrapMeanCi(const std::vector<double>& v, int resamples = 2000);

/// {"mean", "ci95": [lo, hi], "n"} of a sample.
nlohmann::json MeanWithCi(const std::vector<double>& v);

/// Milliseconds a call takes.
template <class F>
double TimeMs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mnemo::tools
