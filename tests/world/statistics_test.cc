// Over many homes, what stands on/in each receptacle type follows the ProcTHOR tables.
#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include "world/home.h"

namespace mnemo::world {
namespace {

struct Freq {
  std::map<std::string, int> receptacles;
  std::map<std::pair<std::string, std::string>, int> pairs;
};

Freq Count(double perturbation, uint64_t first, uint64_t n) {
  HomeOptions opts;
  opts.perturbation = perturbation;
  Freq f;
  for (uint64_t s = first; s < first + n; ++s) {
    const Home h = GenerateHome(s, opts);
    for (const auto& fu : h.furniture) ++f.receptacles[fu.type];
    std::map<std::pair<int, std::string>, bool> seen;  // a receptacle holding two mugs counts once
    for (size_t o = 0; o < h.objects.size(); ++o) seen[{h.initial[o].furniture, h.objects[o].type}] = true;
    for (const auto& [key, v] : seen) ++f.pairs[{h.furniture[key.first].type, key.second}];
  }
  return f;
}

TEST(HomeStatistics, PlacementFrequenciesFollowTheTables) {
  const auto& stats = HouseholdStats::Default();
  const Freq f = Count(0.0, 1000, 250);
  int checked = 0;
  for (const auto& [rtype, contents] : stats.receptacle_contents()) {
    const int n = f.receptacles.count(rtype) ? f.receptacles.at(rtype) : 0;
    if (n < 80) continue;  // too few instances for a tight estimate
    for (const auto& [otype, p] : contents) {
      const TypeInfo* info = stats.Find(otype);
      if (!info || !info->pickupable || p < 0.15) continue;
      const auto it = f.pairs.find({rtype, otype});
      const double freq = it == f.pairs.end() ? 0.0 : static_cast<double>(it->second) / n;
      // Binomial standard error plus slack for the capacity cap and objects too large to fit.
      const double tol = 3.0 * std::sqrt(p * (1 - p) / n) + 0.08;
      EXPECT_NEAR(freq, std::min(p, 0.95), tol) << rtype << " -> " << otype << " over " << n << " receptacles";
      ++checked;
    }
  }
  EXPECT_GE(checked, 10) << "too few (receptacle, object) pairs were testable";
}

TEST(HomeStatistics, PerturbationMakesEachHomeDifferFromTheTables) {
  const auto& stats = HouseholdStats::Default();
  HomeOptions exact;
  exact.perturbation = 0.0;
  for (const auto& [key, p] : GenerateHome(7, exact).placement_p) {
    EXPECT_DOUBLE_EQ(p, std::min(0.95, stats.receptacle_contents().at(key.first).at(key.second)));
  }
  const Home a = GenerateHome(7), b = GenerateHome(8);  // default perturbation 0.5
  int differ_from_table = 0, differ_between_homes = 0, shared = 0;
  for (const auto& [key, p] : a.placement_p) {
    const double table = std::min(0.95, stats.receptacle_contents().at(key.first).at(key.second));
    differ_from_table += std::abs(p - table) > 1e-3 * table;
    auto it = b.placement_p.find(key);
    if (it == b.placement_p.end()) continue;
    ++shared;
    differ_between_homes += std::abs(p - it->second) > 1e-9;
  }
  ASSERT_GT(a.placement_p.size(), 20u);
  EXPECT_GE(differ_from_table, static_cast<int>(0.9 * a.placement_p.size()));
  ASSERT_GT(shared, 10);
  EXPECT_GE(differ_between_homes, static_cast<int>(0.9 * shared));
}

}  // namespace
}  // namespace mnemo::world
