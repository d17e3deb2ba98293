#include "mimo/assignment.h"

#include <limits>

namespace servotune::mimo::internal {

std::vector<int> MinimumCostAssignment(const Eigen::MatrixXd& cost) {
  const int n = static_cast<int>(cost.rows());
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based potentials u (rows), v (columns); row_of_column[0] is the row being inserted.
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0), slack(n + 1);
  std::vector<int> row_of_column(n + 1, 0), previous_column(n + 1, 0);
  std::vector<char> used(n + 1);
  for (int row = 1; row <= n; ++row) {
    row_of_column[0] = row;
    int column = 0;
    std::fill(slack.begin(), slack.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    // Grow a shortest augmenting path from the new row over reduced costs c - u - v >= 0.
    do {
      used[column] = 1;
      const int r = row_of_column[column];
      double delta = inf;
      int next = 0;
      for (int c = 1; c <= n; ++c) {
        if (used[c]) continue;
        const double reduced = cost(r - 1, c - 1) - u[r] - v[c];
        if (reduced < slack[c]) {
          slack[c] = reduced;
          previous_column[c] = column;
        }
        if (slack[c] < delta) {
          delta = slack[c];
          next = c;
        }
      }
      for (int c = 0; c <= n; ++c) {
        if (used[c]) {
          u[row_of_column[c]] += delta;
          v[c] -= delta;
        } else {
          slack[c] -= delta;
        }
      }
      column = next;
    } while (row_of_column[column] != 0);
    // Augment along the path.
    do {
      const int back = previous_column[column];
      row_of_column[column] = row_of_column[back];
      column = back;
    } while (column != 0);
  }
  std::vector<int> column_of_row(n);
  for (int c = 1; c <= n; ++c) column_of_row[row_of_column[c] - 1] = c - 1;
  return column_of_row;
}

}  // namespace servotune::mimo::internal
