#include "bench_util.h"

#include "world/rng.h"

namespace mnemo::tools {

std::pair<double, double> BootstrapMeanCi(const std::vector<double>& v, int resamples) {
  if (v.empty()) return {0.0, 0.0};
  world::Rng rng(0xb0075 + v.size());
  std::vector<double> means;
  means.reserve(resamples);
  for (int b = 0; b < resamples; ++b) {
    double sum = 0;
    for (size_t k = 0; k < v.size(); ++k) sum += v[rng.Index(v.size())];
    means.push_back(sum / v.size());
  }
  return {Percentile(means, 0.025), Percentile(means, 0.975)};
}

nlohmann::json MeanWithCi(const std::vector<double>& v) {
  const auto [lo, hi] = BootstrapMeanCi(v);
  const double mean = v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  return {{"mean", mean}, {"ci95", {lo, hi}}, {"n", v.size()}};
}

}  // namespace mnemo::tools
