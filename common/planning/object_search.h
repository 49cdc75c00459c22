#pragma once
// Model-based object search (LLM-LSP): each unsearched receptacle a has a travel distance D, a
// search cost R and a success probability P_S(a); the expected cost of searching in order
//   Q(a) = D(a) + R(a) + (1 - P_S(a)) * min_a' Q(a')
// is minimised exactly by dynamic programming over subsets of the candidate set (the 8 nearest
// plus the 8 most likely, as in the paper). Baselines in the same interface: nearest-first
// (myopic optimistic), most-likely-first (myopic learned) and a privileged oracle.
#include <string>
#include <vector>

namespace mnemo::planning {

/// Costs for one decision: candidates 0..n-1. Distances in metres; search costs in metres too.
struct SearchProblem {
  std::vector<double> p;                     ///< P_S per candidate, in [0, 1]
  std::vector<double> search_cost;           ///< R per candidate
  std::vector<double> from_robot;            ///< D(robot, a)
  std::vector<std::vector<double>> between;  ///< D(a, b)
};

struct SearchPlan {
  std::vector<int> order;   ///< candidates in search order (all of them)
  double expected_cost = 0; ///< metres, under the model
};

/// Exact minimum expected cost (DP over subsets, O(2^n n^2)); n <= 20.
SearchPlan SolveExpectedCost(const SearchProblem& problem);
/// The expected cost of searching in `order` (the objective SolveExpectedCost minimises).
double ExpectedCostOfOrder(const SearchProblem& problem, const std::vector<int>& order);

enum class SearchStrategy { kLsp, kMyopicOptimistic, kMyopicLearned, kOracle };
const char* StrategyName(SearchStrategy s);
bool ParseStrategy(const std::string& name, SearchStrategy* out);

/// One unsearched receptacle as the policy sees it.
struct Receptacle {
  int id;              ///< caller's index
  double p;            ///< P_S for the sought object
  double search_cost;  ///< R
  double from_robot;   ///< D(robot, this)
};

struct SearchPolicyOptions {
  int nearest = 8;      ///< candidates by distance ...
  int most_likely = 8;  ///< ... plus by probability (the paper's 8 + 8)
};

/// The next receptacle to search. `between(i, j)` gives D between receptacles by their ids.
/// `truth` (oracle only): ids that hold the object. -1 when `unsearched` is empty.
/// The receptacles the exact search considers (indices into `unsearched`, ascending): the
/// `nearest` nearest, plus the `most_likely` most likely of the rest, as in the LLM-LSP paper, so
/// there are min(n, nearest + most_likely) of them.
std::vector<int> CandidateSet(const std::vector<Receptacle>& unsearched, const SearchPolicyOptions& options);

template <class Between>
int NextReceptacle(SearchStrategy strategy, const std::vector<Receptacle>& unsearched, Between&& between,
                   const std::vector<int>& truth, const SearchPolicyOptions& options, SearchPlan* plan_out = nullptr);

}  // namespace mnemo::planning

#include "planning/object_search_impl.h"
