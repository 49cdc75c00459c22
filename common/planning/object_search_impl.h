#pragma once
// Template part of object_search.h.
#include <algorithm>
#include <limits>
#include <set>

namespace mnemo::planning {

template <class Between>
int NextReceptacle(SearchStrategy strategy, const std::vector<Receptacle>& unsearched, Between&& between,
                   const std::vector<int>& truth, const SearchPolicyOptions& options, SearchPlan* plan_out) {
  if (unsearched.empty()) return -1;
  auto by = [&](auto key) {
    return std::min_element(unsearched.begin(), unsearched.end(), [&](const Receptacle& a, const Receptacle& b) { return key(a) < key(b); })->id;
  };
  switch (strategy) {
    case SearchStrategy::kMyopicOptimistic:
      return by([](const Receptacle& r) { return r.from_robot; });
    case SearchStrategy::kMyopicLearned:
      // Most likely first; nearer breaks ties.
      return by([](const Receptacle& r) { return -r.p * 1e6 + r.from_robot; });
    case SearchStrategy::kOracle: {
      std::set<int> holds(truth.begin(), truth.end());
      int best = -1;
      double d = std::numeric_limits<double>::infinity();
      for (const auto& r : unsearched) {
        if (holds.count(r.id) && r.from_robot < d) {
          d = r.from_robot;
          best = r.id;
        }
      }
      return best >= 0 ? best : by([](const Receptacle& r) { return r.from_robot; });
    }
    case SearchStrategy::kLsp:
      break;
  }
  const std::vector<int> cand = CandidateSet(unsearched, options);
  SearchProblem prob;
  for (int c : cand) {
    prob.p.push_back(unsearched[c].p);
    prob.search_cost.push_back(unsearched[c].search_cost);
    prob.from_robot.push_back(unsearched[c].from_robot);
  }
  prob.between.assign(cand.size(), std::vector<double>(cand.size(), 0.0));
  for (size_t i = 0; i < cand.size(); ++i) {
    for (size_t j = 0; j < cand.size(); ++j) {
      if (i != j) prob.between[i][j] = between(unsearched[cand[i]].id, unsearched[cand[j]].id);
    }
  }
  const SearchPlan plan = SolveExpectedCost(prob);
  if (plan_out) {
    *plan_out = plan;
    for (auto& o : plan_out->order) o = unsearched[cand[o]].id;
  }
  return plan.order.empty() ? -1 : unsearched[cand[plan.order[0]]].id;
}

}  // namespace mnemo::planning
