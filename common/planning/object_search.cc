#include "planning/object_search.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mnemo::planning {

const char* StrategyName(SearchStrategy s) {
  switch (s) {
    case SearchStrategy::kLsp: return "lsp";
    case SearchStrategy::kMyopicOptimistic: return "myopic-optimistic";
    case SearchStrategy::kMyopicLearned: return "myopic-learned";
    case SearchStrategy::kOracle: return "oracle";
  }
  return "?";
}

bool ParseStrategy(const std::string& name, SearchStrategy* out) {
  for (SearchStrategy s : {SearchStrategy::kLsp, SearchStrategy::kMyopicOptimistic, SearchStrategy::kMyopicLearned,
                           SearchStrategy::kOracle}) {
    if (name == StrategyName(s)) {
      *out = s;
      return true;
    }
  }
  return false;
}

double ExpectedCostOfOrder(const SearchProblem& pr, const std::vector<int>& order) {
  double cost = 0, reach = 1.0;  // probability that the search gets this far
  int prev = -1;
  for (int a : order) {
    const double d = prev < 0 ? pr.from_robot[a] : pr.between[prev][a];
    cost += reach * (d + pr.search_cost[a]);
    reach *= 1.0 - pr.p[a];
    prev = a;
  }
  return cost;
}

SearchPlan SolveExpectedCost(const SearchProblem& pr) {
  const int n = static_cast<int>(pr.p.size());
  SearchPlan plan;
  if (n == 0) return plan;
  if (n > 20) throw std::invalid_argument("SolveExpectedCost: more than 20 candidates");
  const uint32_t full = (1u << n) - 1;
  // g[S * n + a]: expected remaining cost with S searched (all failed) and the robot at a (a in S).
  // Filled from the full set down; g[full][a] = 0 (nothing left to try).
  std::vector<float> g(static_cast<size_t>(full + 1) * n, 0.0f);
  std::vector<int8_t> next(static_cast<size_t>(full + 1) * n, -1);
  std::vector<float> stay(n);   // R_b, as float for the inner loop
  std::vector<float> fail(n);   // 1 - P_b
  std::vector<float> dist(static_cast<size_t>(n) * n);
  for (int b = 0; b < n; ++b) {
    stay[b] = static_cast<float>(pr.search_cost[b]);
    fail[b] = static_cast<float>(1.0 - pr.p[b]);
    for (int a = 0; a < n; ++a) dist[a * n + b] = static_cast<float>(a == b ? 0.0 : pr.between[a][b]);
  }
  for (uint32_t S = full - 1; S > 0; --S) {
    for (int a = 0; a < n; ++a) {
      if (!(S & (1u << a))) continue;
      float best = std::numeric_limits<float>::infinity();
      int8_t arg = -1;
      const float* da = &dist[a * n];
      for (int b = 0; b < n; ++b) {
        if (S & (1u << b)) continue;
        const float q = da[b] + stay[b] + fail[b] * g[static_cast<size_t>(S | (1u << b)) * n + b];
        if (q < best) {
          best = q;
          arg = static_cast<int8_t>(b);
        }
      }
      g[static_cast<size_t>(S) * n + a] = best;
      next[static_cast<size_t>(S) * n + a] = arg;
    }
  }
  double best = std::numeric_limits<double>::infinity();
  int first = 0;
  for (int b = 0; b < n; ++b) {
    const double q = pr.from_robot[b] + pr.search_cost[b] + (1.0 - pr.p[b]) * g[static_cast<size_t>(1u << b) * n + b];
    if (q < best) {
      best = q;
      first = b;
    }
  }
  plan.expected_cost = best;
  uint32_t S = 1u << first;
  int a = first;
  plan.order.push_back(first);
  while (S != full) {
    const int b = next[static_cast<size_t>(S) * n + a];
    if (b < 0) break;
    plan.order.push_back(b);
    S |= 1u << b;
    a = b;
  }
  return plan;
}

std::vector<int> CandidateSet(const std::vector<Receptacle>& unsearched, const SearchPolicyOptions& options) {
  std::vector<int> idx(unsearched.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  // Ties broken by index: the set does not depend on the sort's implementation.
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return unsearched[a].from_robot != unsearched[b].from_robot ? unsearched[a].from_robot < unsearched[b].from_robot : a < b;
  });
  const size_t near = std::min(idx.size(), static_cast<size_t>(std::max(0, options.nearest)));
  std::vector<int> chosen(idx.begin(), idx.begin() + near);
  std::vector<int> rest(idx.begin() + near, idx.end());
  std::sort(rest.begin(), rest.end(), [&](int a, int b) { return unsearched[a].p != unsearched[b].p ? unsearched[a].p > unsearched[b].p : a < b; });
  for (size_t k = 0; k < rest.size() && k < static_cast<size_t>(std::max(0, options.most_likely)); ++k) chosen.push_back(rest[k]);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace mnemo::planning
