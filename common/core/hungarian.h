#pragma once
// Minimum-cost one-to-one assignment (Hungarian algorithm, O(n^2 m)) for association and for
// graph matching in the perception metrics.
#include <vector>

namespace mnemo {

/// cost[i][j] for row i, column j; entries >= `forbidden` may not be assigned. Returns, per row,
/// the assigned column or -1. Rows and columns may differ in number.
std::vector<int> SolveAssignment(const std::vector<std::vector<double>>& cost, double forbidden);

}  // namespace mnemo
