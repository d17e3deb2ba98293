// The conic model (problem.h): blocks of linear rows and of 3-dimensional modulus cones.
#include "servotune/sdk/conic/problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace servotune::conic {
namespace {

std::string Shape(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

// Throws std::invalid_argument "<kind> block '<name>': <what>".
[[noreturn]] void ThrowBlockError(const char* kind, const std::string& name,
                                  const std::string& what) {
  throw std::invalid_argument(std::string(kind) + " block '" + name + "': " + what);
}

}  // namespace

Problem::Problem(int num_variables) : n_(num_variables) {
  if (num_variables < 0) {
    throw std::invalid_argument("num_variables: " + std::to_string(num_variables) + " is negative");
  }
  c_ = Eigen::VectorXd::Zero(n_);
}

int Problem::num_linear() const {
  int total = 0;
  for (const LinearBlock& block : linear_) total += block.size();
  return total;
}

int Problem::num_cones() const {
  int total = 0;
  for (const ConeBlock& block : cones_) total += block.size();
  return total;
}

void Problem::SetObjective(const Eigen::VectorXd& c) {
  if (c.size() != n_) {
    throw std::invalid_argument("objective: has " + std::to_string(c.size()) +
                                " entries, the problem has " + std::to_string(n_) + " variables");
  }
  c_ = c;
}

int Problem::AddLinear(std::string name, Eigen::MatrixXd G, Eigen::VectorXd h) {
  if (G.cols() != n_) {
    ThrowBlockError("linear", name,
                    "G is " + Shape(G.rows(), G.cols()) + ", expected " + std::to_string(n_) +
                        " columns (one per variable)");
  }
  if (G.rows() != h.size()) {
    ThrowBlockError("linear", name,
                    "G has " + std::to_string(G.rows()) + " rows but h has " +
                        std::to_string(h.size()) + " entries");
  }
  linear_.push_back(LinearBlock{std::move(name), std::move(G), std::move(h)});
  return static_cast<int>(linear_.size()) - 1;
}

int Problem::AddCones(std::string name, Eigen::VectorXcd a, Eigen::MatrixXcd A, Eigen::VectorXd b,
                      Eigen::MatrixXd g) {
  const Eigen::Index m = a.size();
  if (A.rows() != m || A.cols() != n_) {
    ThrowBlockError("cone", name,
                    "A is " + Shape(A.rows(), A.cols()) + ", expected " + Shape(m, n_) +
                        " (cones x variables)");
  }
  if (b.size() != m) {
    ThrowBlockError(
        "cone", name,
        "b has " + std::to_string(b.size()) + " entries, expected " + std::to_string(m));
  }
  // An empty g (0 x 0) stands for g = 0, so blocks without a variable right-hand side cost nothing.
  if (g.size() == 0) {
    g = Eigen::MatrixXd::Zero(m, n_);
  } else if (g.rows() != m || g.cols() != n_) {
    ThrowBlockError("cone", name,
                    "g is " + Shape(g.rows(), g.cols()) + ", expected " + Shape(m, n_) +
                        " (cones x variables)");
  }
  cones_.push_back(
      ConeBlock{std::move(name), std::move(a), std::move(A), std::move(b), std::move(g)});
  return static_cast<int>(cones_.size()) - 1;
}

int Problem::AddBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  if (lower.size() != n_ || upper.size() != n_) {
    throw std::invalid_argument("bounds: lower has " + std::to_string(lower.size()) +
                                " and upper " + std::to_string(upper.size()) +
                                " entries, expected " + std::to_string(n_));
  }
  const auto finite = [](double v) { return std::isfinite(v); };
  const int rows = static_cast<int>(std::count_if(lower.begin(), lower.end(), finite) +
                                    std::count_if(upper.begin(), upper.end(), finite));
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(rows, n_);
  Eigen::VectorXd h(rows);
  int row = 0;
  for (int i = 0; i < n_; ++i) {
    if (std::isfinite(lower[i])) {  // -x_i <= -lower_i
      G(row, i) = -1.0;
      h[row++] = -lower[i];
    }
    if (std::isfinite(upper[i])) {  // x_i <= upper_i
      G(row, i) = 1.0;
      h[row++] = upper[i];
    }
  }
  return AddLinear("bounds", std::move(G), std::move(h));
}

double Problem::MaxViolation(const Eigen::VectorXd& x) const {
  if (x.size() != n_) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (const LinearBlock& block : linear_) {
    if (block.size() == 0) continue;
    worst = std::max(worst, (block.G * x - block.h).maxCoeff());
  }
  const Eigen::VectorXcd xc = x.cast<std::complex<double>>();
  for (const ConeBlock& block : cones_) {
    if (block.size() == 0) continue;
    const Eigen::ArrayXd lhs = (block.a + block.A * xc).array().abs();
    const Eigen::ArrayXd rhs = (block.b + block.g * x).array();
    worst = std::max(worst, (lhs - rhs).maxCoeff());
  }
  return worst;
}

}  // namespace servotune::conic
