#pragma once
// DDAFT's episode sampler (EPM paper §4.2): roll out where the policy fails most. Each training
// episode keeps its attempts and successes; the next episodes are drawn from a softmax over
// failure rates with temperature tau, p_i = exp(f_i / tau) / sum_j exp(f_j / tau), where f_i is
// the episode's failure rate and 1 for an episode with no success yet (never tried, or tried and
// always failed), so those come first. Uniform sampling is the baseline at the same budget.
//
// Two pitfalls of prioritised level replay (facebookresearch/level-replay) are avoided by
// construction: the temperature divides the score in one place (Probabilities()), and results
// are counted, never assigned, so several workers replaying one episode all count.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace mnemo::trainer {

struct EpisodeSpec {
  uint64_t home_seed = 0;
  int task_kind = 0;  ///< the world's TaskKind
  std::string key() const { return "home" + std::to_string(home_seed) + "_k" + std::to_string(task_kind); }
};

enum class Sampling { kDdaft, kUniform };

struct SamplerOptions {
  Sampling sampling = Sampling::kDdaft;
  double temperature = 0.3;  ///< tau > 0; large tau -> uniform, small -> always the worst
};

class EpisodePool {
 public:
  EpisodePool(std::vector<EpisodeSpec> episodes, SamplerOptions options);

  /// The sampling distribution now (sums to 1).
  std::vector<double> Probabilities() const;
  /// `n` draws (with replacement) from Probabilities().
  std::vector<size_t> Sample(size_t n, std::mt19937_64* rng) const;
  /// One rollout of episode `i` ended. Counts add up: concurrent rollouts of one episode each count.
  void Record(size_t i, bool success);

  /// f_i: 1 without a success yet, else failures / attempts.
  double FailureRate(size_t i) const;
  uint32_t attempts(size_t i) const { return stats_[i].attempts; }
  uint32_t successes(size_t i) const { return stats_[i].successes; }
  /// Sets episode `i`'s counts (a restarted trainer's saved results).
  void SetCounts(size_t i, uint32_t attempts, uint32_t successes) { stats_[i] = {attempts, successes}; }
  size_t size() const { return episodes_.size(); }
  const EpisodeSpec& episode(size_t i) const { return episodes_[i]; }

 private:
  struct Stats {
    uint32_t attempts = 0, successes = 0;
  };
  std::vector<EpisodeSpec> episodes_;
  std::vector<Stats> stats_;
  SamplerOptions options_;
};

}  // namespace mnemo::trainer
