// The minimum-cost perfect matching of an n x n cost matrix (the assignment problem), by the
// Hungarian method with row and column potentials (Kuhn-Munkres, O(n^3)). Exact for every n; the
// characteristic-loci tracking uses it to match the eigenvalues at one frequency to the loci.
#pragma once

#include <Eigen/Dense>
#include <vector>

namespace servotune::mimo::internal {

// column_of_row[r] = the column assigned to row r, minimising sum_r cost(r, column_of_row[r]).
std::vector<int> MinimumCostAssignment(const Eigen::MatrixXd& cost);

}  // namespace servotune::mimo::internal
