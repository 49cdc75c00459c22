#pragma once
// A deterministic random generator: the same seed gives the same stream on every platform and
// standard library (std::*_distribution are implementation-defined, so they are not used).
#include <cmath>
#include <cstdint>

namespace mnemo::world {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { Seed(seed); }
  void Seed(uint64_t seed) {
    // splitmix64 spreads nearby seeds (0, 1, 2, ...) over the state space.
    state_ = seed + 0x9e3779b97f4a7c15ull;
    Next();
  }
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  /// [0, 1)
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// [0, n); n > 0
  uint64_t Index(uint64_t n) { return Next() % n; }
  int Int(int lo, int hi) { return lo + static_cast<int>(Index(static_cast<uint64_t>(hi - lo + 1))); }
  bool Bernoulli(double p) { return Uniform() < p; }
  double Normal(double mean = 0.0, double sigma = 1.0) {
    // Box-Muller; one value per call keeps the stream simple to reason about.
    const double u1 = 1.0 - Uniform();
    const double u2 = Uniform();
    return mean + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  uint64_t state() const { return state_; }
  void set_state(uint64_t s) { state_ = s; }

 private:
  uint64_t state_ = 0;
};

}  // namespace mnemo::world
