#pragma once
// Shared by the `mnemo bench` commands: summary statistics and seed ranges.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <optional>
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

/// CPU time this process used so far (user + system, every thread), seconds.
inline double SelfCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) / 1e6;
}

/// The transport benches' frame bytes: a made image (its byte i is FramePattern(i); all-zero pages
/// could be deduplicated or compressed on the way) whose first and last 8 bytes carry the frame's
/// number. A reader that checks them sees a stale or overwritten slot: the image alone is the same
/// in every frame.
inline uint8_t FramePattern(size_t i) { return static_cast<uint8_t>(i * 7 + (i >> 11)); }
inline void MarkFrame(uint8_t* bytes, size_t n, uint64_t seq) {
  if (n < 16) return;
  std::memcpy(bytes, &seq, 8);
  std::memcpy(bytes + n - 8, &seq, 8);
}
/// Whether `bytes` (n of them) carry frame `seq` at both ends and the image between.
inline bool FrameIntact(const uint8_t* bytes, size_t n, uint64_t seq) {
  if (n < 16) return false;
  uint64_t head = 0, tail = 0;
  std::memcpy(&head, bytes, 8);
  std::memcpy(&tail, bytes + n - 8, 8);
  return head == seq && tail == seq && bytes[n / 2] == FramePattern(n / 2);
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

/// A 95% interval of a figure, [lo, hi].
struct Interval {
  double lo = 0, hi = 0;
};
/// The "ci95" of a MeanWithCi() object.
Interval CiOf(const nlohmann::json& mean_with_ci);

/// A benchmark's figures against its targets, one row each: what `mnemo bench results` puts in
/// the README's results table (docs/benchmarks.md has the method). A target on a figure with an
/// interval is met only when the whole interval is on its side (the point estimate alone may be
/// luck); a figure without one (a count, a time, a deterministic score) is met by its value.
class BenchResults {
 public:
  void AtLeast(const std::string& figure, double measured, double bound, std::optional<Interval> ci = {},
               const std::string& unit = "");
  void AtMost(const std::string& figure, double measured, double bound, std::optional<Interval> ci = {},
              const std::string& unit = "");
  /// A paired gain whose point estimate must reach `bound` and whose interval must exclude no gain
  /// (its lower end above `floor`): "at least +0.06, and surely better", where an interval that
  /// whole sits above +0.06 would ask for more homes than a bench can run.
  void GainOf(const std::string& figure, double measured, double bound, Interval ci, double floor = 0,
              const std::string& unit = "");
  /// A figure with no target, reported beside the others.
  void Reported(const std::string& figure, double measured, std::optional<Interval> ci = {}, const std::string& unit = "");
  /// A target stated in words that the bench judged itself (an ordering of three arms).
  void Judged(const std::string& figure, const std::string& measured, const std::string& target, bool met);

  const nlohmann::json& rows() const { return rows_; }
  /// Every row with a target met (a bench with no targets meets them).
  bool AllMet() const { return all_met_; }

 private:
  void Add(const std::string& figure, double measured, const std::string& unit, std::optional<Interval> ci,
           const std::string& target, std::optional<bool> met);
  nlohmann::json rows_ = nlohmann::json::array();
  bool all_met_ = true;
};

/// Prints a bench's JSON with "results" (the rows), "meets_targets" (every target met), "mnemo"
/// (version and commit) and "machine" (cores, CPU model) added: the file docs/benchmarks/<bench>.json
/// keeps, from which the README's results table is made.
void PrintBenchJson(nlohmann::json out, const BenchResults& results);

/// A bench's scratch directory (/tmp/mnemo-bench-<name>-XXXXXX), removed with all it holds when
/// this goes out of scope, on every way out of the bench.
class ScratchDir {
 public:
  /// nullopt, after saying why on stderr, when it cannot be made.
  static std::optional<ScratchDir> Make(const std::string& bench);
  ScratchDir(ScratchDir&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir();
  const std::string& path() const { return path_; }

 private:
  explicit ScratchDir(std::string path) : path_(std::move(path)) {}
  std::string path_;
};

/// The markdown results table (README, between the results markers) of the bench JSON files in
/// `dir`: benchmark, figure, measured, 95% interval, target, met; one row per target (figures
/// reported without one stay in the JSON). False with `error` naming a file that is not a bench's JSON.
bool ResultsTable(const std::string& dir, std::string* table, std::string* error);

/// Milliseconds a call takes.
template <class F>
double TimeMs(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace mnemo::tools
