// General smooth nonlinear programs (DESIGN.md §4: refining GA results, constrained ILC updates),
// solved by Ipopt (nlp/solver.h):
//   minimise f(x)  subject to  x_lower <= x <= x_upper,  c_lower <= c(x) <= c_upper,
// with x in R^n and c: R^n -> R^m twice continuously differentiable. An infinite bound (+-inf) is
// no bound; c_lower[i] == c_upper[i] makes row i an equality.
//
// The problem is a set of callbacks over Eigen vectors. Each returns false when it cannot evaluate
// at x (e.g. outside a domain); Ipopt then shortens its step. Derivatives are the user's: the
// Jacobian either dense (m x n) or on a fixed sparsity pattern, the Hessian of the Lagrangian
// either given (dense or sparse, lower triangle) or left out, in which case Ipopt builds a
// limited-memory quasi-Newton (L-BFGS) approximation.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::nlp {

// The structural non-zeros of a sparse matrix: entry e is (rows[e], cols[e]), 0-based, and the
// callbacks write the values in this order. Duplicates are summed by Ipopt.
struct SparsityPattern {
  std::vector<int> rows;
  std::vector<int> cols;
  int size() const { return static_cast<int>(rows.size()); }
  void Add(int row, int col) {
    rows.push_back(row);
    cols.push_back(col);
  }
};

struct Problem {
  int num_variables = 0;    // n >= 1
  int num_constraints = 0;  // m >= 0

  // Bounds on x, n each; empty means unbounded on that side.
  Eigen::VectorXd variable_lower;
  Eigen::VectorXd variable_upper;
  // Bounds on c(x), m each; required when m > 0 (use -inf/+inf for a one-sided row).
  Eigen::VectorXd constraint_lower;
  Eigen::VectorXd constraint_upper;

  // f(x).
  std::function<bool(const Eigen::VectorXd& x, double* f)> objective;
  // grad f(x), n entries.
  std::function<bool(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> gradient)> gradient;
  // c(x), m entries (required when m > 0).
  std::function<bool(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> c)> constraints;

  // Jacobian dc/dx, exactly one of the two forms when m > 0:
  //   dense: the m x n matrix (arrives sized m x n);
  std::function<bool(const Eigen::VectorXd& x, Eigen::MatrixXd* jacobian)> dense_jacobian;
  //   sparse: the values of the entries of jacobian_pattern, in its order.
  SparsityPattern jacobian_pattern;
  std::function<bool(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> values)> sparse_jacobian;

  // Hessian of the Lagrangian  sigma * hess f(x) + sum_i lambda_i * hess c_i(x)  (optional; at most
  // one form; without one Ipopt uses L-BFGS):
  //   dense: the n x n matrix (arrives sized n x n; only its lower triangle is read);
  std::function<bool(const Eigen::VectorXd& x, double sigma, const Eigen::VectorXd& lambda,
                     Eigen::MatrixXd* hessian)>
      dense_hessian;
  //   sparse: the values of hessian_pattern, whose entries must lie in the lower triangle (row >=
  //   col).
  SparsityPattern hessian_pattern;
  std::function<bool(const Eigen::VectorXd& x, double sigma, const Eigen::VectorXd& lambda,
                     Eigen::Ref<Eigen::VectorXd> values)>
      sparse_hessian;

  bool has_hessian() const { return dense_hessian || sparse_hessian; }

  // Sizes, bound order, NaN in bounds, exactly one Jacobian form, patterns in range. The field path
  // of an error starts at the member, e.g. "variable_lower[2]".
  Status Validate() const;
};

}  // namespace servotune::nlp
