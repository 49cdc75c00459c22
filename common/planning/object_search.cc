#include "planning/object_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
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
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // g[S * w + a]: expected remaining cost with S searched (all failed) and the robot at a (a in S;
  // entries for a not in S are filled but never read). Filled from the full set down; g[full][.] = 0
  // (nothing left to try). Floats: the table is 2^n * w entries (4 MB at the paper's n = 16) and the
  // costs are metres, far from float's limits. Rows are padded to w, a multiple of 4.
  //
  // For each state S and each next candidate b not in S, the part that does not depend on where
  // the robot stands, h = R_b + (1 - P_b) g[S + b][b], is read once; then all of S's row is
  // relaxed at once, g[S][a] = min(g[S][a], D(a, b) + h), over a contiguous column of D. That is
  // the O(2^n n^2) part: branch-free adds and mins over whole rows, which the compiler vectorises,
  // and no per-entry minimum to reduce. No argmin table: the plan is re-derived along its one path.
  const int w = (n + 3) & ~3;
  std::vector<float> g(static_cast<size_t>(full + 1) * w, 0.0f);
  std::vector<float> stay(n), fail(n);
  std::vector<float> to(static_cast<size_t>(n) * w, 0.0f);  // to[b * w + a] = D(a, b)
  for (int b = 0; b < n; ++b) {
    stay[b] = static_cast<float>(pr.search_cost[b]);
    fail[b] = static_cast<float>(1.0 - pr.p[b]);
    for (int a = 0; a < n; ++a) to[b * w + a] = static_cast<float>(a == b ? 0.0 : pr.between[a][b]);
  }
  auto h = [&](uint32_t S, int b) { return stay[b] + fail[b] * g[static_cast<size_t>(S | (1u << b)) * w + b]; };
  for (uint32_t S = full - 1; S > 0; --S) {
    float* row = &g[static_cast<size_t>(S) * w];
    std::fill(row, row + w, kInf);
    for (uint32_t open = full & ~S; open; open &= open - 1) {
      const int b = __builtin_ctz(open);
      const float hb = h(S, b);
      const float* col = &to[b * w];
      for (int a = 0; a < w; ++a) row[a] = std::min(row[a], col[a] + hb);
    }
  }
  // The first choice is from the robot (nothing searched yet), then each next one from the last.
  auto argmin = [&](uint32_t S, auto&& from) {
    int arg = -1;
    float best = kInf;
    for (uint32_t open = full & ~S; open; open &= open - 1) {
      const int b = __builtin_ctz(open);
      const float q = from(b) + h(S, b);
      if (q < best) {
        best = q;
        arg = b;
      }
    }
    return std::pair{arg, best};
  };
  auto [a, cost] = argmin(0, [&](int b) { return static_cast<float>(pr.from_robot[b]); });
  plan.expected_cost = cost;
  for (uint32_t S = 0; a >= 0;) {
    plan.order.push_back(a);
    S |= 1u << a;
    const int at = a;
    a = argmin(S, [&](int b) { return to[b * w + at]; }).first;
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
