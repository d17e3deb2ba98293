#include "servotune/sdk/nlp/problem.h"

#include <cmath>
#include <cstdio>
#include <string>

#include "servotune/sdk/text.h"

namespace servotune::nlp {
namespace {

// "(row, col)"; built with snprintf, as GCC 12 warns falsely (-Wrestrict) on "(" + std::string.
std::string Entry(int row, int col) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "(%d, %d)", row, col);
  return buffer;
}

// Bounds lower[i] <= upper[i], no NaN; either vector may be empty when `optional`.
Status ValidateBounds(const char* lower_name, const Eigen::VectorXd& lower, const char* upper_name,
                      const Eigen::VectorXd& upper, int size, bool optional) {
  if (!(optional && lower.size() == 0) && lower.size() != size) {
    return InvalidArgument(lower_name, "has " + std::to_string(lower.size()) +
                                           " entries, expected " + std::to_string(size));
  }
  if (!(optional && upper.size() == 0) && upper.size() != size) {
    return InvalidArgument(upper_name, "has " + std::to_string(upper.size()) +
                                           " entries, expected " + std::to_string(size));
  }
  for (int i = 0; i < lower.size(); ++i) {
    if (std::isnan(lower[i]) || lower[i] == HUGE_VAL) {
      return InvalidArgument(Indexed(lower_name, i), Number(lower[i]) + " is not a lower bound");
    }
  }
  for (int i = 0; i < upper.size(); ++i) {
    if (std::isnan(upper[i]) || upper[i] == -HUGE_VAL) {
      return InvalidArgument(Indexed(upper_name, i), Number(upper[i]) + " is not an upper bound");
    }
  }
  if (lower.size() == size && upper.size() == size) {
    for (int i = 0; i < size; ++i) {
      if (lower[i] > upper[i]) {
        return InvalidArgument(Indexed(lower_name, i), Number(lower[i]) + " is greater than " +
                                                           Indexed(upper_name, i) + " = " +
                                                           Number(upper[i]));
      }
    }
  }
  return Status::Ok();
}

Status ValidatePattern(const char* name, const SparsityPattern& pattern, int rows, int cols,
                       bool lower_triangle) {
  if (pattern.rows.size() != pattern.cols.size()) {
    return InvalidArgument(name, std::to_string(pattern.rows.size()) + " rows but " +
                                     std::to_string(pattern.cols.size()) + " cols");
  }
  for (int e = 0; e < pattern.size(); ++e) {
    const int r = pattern.rows[e], c = pattern.cols[e];
    if (r < 0 || r >= rows || c < 0 || c >= cols) {
      return InvalidArgument(Indexed(name, e), Entry(r, c) + " is outside the " +
                                                   std::to_string(rows) + " x " +
                                                   std::to_string(cols) + " matrix");
    }
    if (lower_triangle && r < c) {
      return InvalidArgument(Indexed(name, e), Entry(r, c) + " is above the diagonal");
    }
  }
  return Status::Ok();
}

}  // namespace

Status Problem::Validate() const {
  if (num_variables < 1) {
    return InvalidArgument("num_variables", std::to_string(num_variables) + " is not positive");
  }
  if (num_constraints < 0) {
    return InvalidArgument("num_constraints", std::to_string(num_constraints) + " is negative");
  }
  if (!objective) return InvalidArgument("objective", "is not set");
  if (!gradient) return InvalidArgument("gradient", "is not set");
  if (Status s = ValidateBounds("variable_lower", variable_lower, "variable_upper", variable_upper,
                                num_variables, /*optional=*/true);
      !s.ok()) {
    return s;
  }
  if (num_constraints > 0) {
    if (Status s = ValidateBounds("constraint_lower", constraint_lower, "constraint_upper",
                                  constraint_upper, num_constraints, /*optional=*/false);
        !s.ok()) {
      return s;
    }
    if (!constraints) return InvalidArgument("constraints", "is not set but num_constraints > 0");
    if (static_cast<bool>(dense_jacobian) == static_cast<bool>(sparse_jacobian)) {
      return InvalidArgument("dense_jacobian",
                             "exactly one of dense_jacobian and sparse_jacobian must be set");
    }
    if (sparse_jacobian) {
      if (Status s = ValidatePattern("jacobian_pattern", jacobian_pattern, num_constraints,
                                     num_variables, /*lower_triangle=*/false);
          !s.ok()) {
        return s;
      }
    }
  }
  if (dense_hessian && sparse_hessian) {
    return InvalidArgument("dense_hessian", "at most one of dense_hessian and sparse_hessian");
  }
  if (sparse_hessian) {
    return ValidatePattern("hessian_pattern", hessian_pattern, num_variables, num_variables,
                           /*lower_triangle=*/true);
  }
  return Status::Ok();
}

}  // namespace servotune::nlp
