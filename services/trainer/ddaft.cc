#include "ddaft.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mnemo::trainer {

EpisodePool::EpisodePool(std::vector<EpisodeSpec> episodes, SamplerOptions options)
    : episodes_(std::move(episodes)), stats_(episodes_.size()), options_(options) {
  if (!(options_.temperature > 0)) throw std::invalid_argument("DDAFT temperature must be > 0");
}

double EpisodePool::FailureRate(size_t i) const {
  const Stats& s = stats_.at(i);
  if (s.successes == 0) return 1.0;
  return static_cast<double>(s.attempts - s.successes) / s.attempts;
}

std::vector<double> EpisodePool::Probabilities() const {
  std::vector<double> p(episodes_.size(), episodes_.empty() ? 0.0 : 1.0 / episodes_.size());
  if (options_.sampling == Sampling::kUniform || episodes_.empty()) return p;
  // exp((f_i - max f) / tau): the same distribution, without overflow for a small tau.
  double top = 0;
  for (size_t i = 0; i < p.size(); ++i) top = std::max(top, FailureRate(i));
  double sum = 0;
  for (size_t i = 0; i < p.size(); ++i) sum += p[i] = std::exp((FailureRate(i) - top) / options_.temperature);
  for (auto& x : p) x /= sum;
  return p;
}

std::vector<size_t> EpisodePool::Sample(size_t n, std::mt19937_64* rng) const {
  const auto p = Probabilities();
  std::discrete_distribution<size_t> pick(p.begin(), p.end());
  std::vector<size_t> out(n);
  for (auto& i : out) i = pick(*rng);
  return out;
}

void EpisodePool::Record(size_t i, bool success) {
  Stats& s = stats_.at(i);
  ++s.attempts;
  s.successes += success;
}

}  // namespace mnemo::trainer
