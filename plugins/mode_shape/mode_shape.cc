// The mode shapes of mode_shape.h: the angles (23), the transformation (11), the cost J (22) and
// its genetic search, and the lines J is evaluated on. design.cc uses them for the whole design.
#include "mode_shape.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>

#include "notches.h"
#include "servotune/sdk/frf.h"

namespace servotune::mode_shape {

namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();

// (23) for n = theta.size() + 1 entries into b: the one implementation ShapeFromAngles and the
// allocation-free cost share.
void ShapeFromAnglesInto(const double* theta, int n, double* b) {
  double p = 1.0;  // prod_{m <= j} cos t_m
  for (int j = 0; j < n - 1; ++j) {
    b[n - 1 - j] = p * std::sin(theta[j]);
    p *= std::cos(theta[j]);
  }
  b[0] = p;
}

}  // namespace

// ---- (23), (11) --------------------------------------------------------------------------------

Eigen::VectorXd ShapeFromAngles(const Eigen::VectorXd& theta_rad) {
  Eigen::VectorXd b(theta_rad.size() + 1);
  ShapeFromAnglesInto(theta_rad.data(), static_cast<int>(b.size()), b.data());
  return b;
}

Eigen::VectorXd AnglesFromShape(const Eigen::VectorXd& b_in) {
  Eigen::VectorXd b = b_in.normalized();
  if (b(0) < 0) b = -b;
  const int n = static_cast<int>(b.size());
  Eigen::VectorXd theta(n - 1);
  for (int j = 0; j < n - 1; ++j) theta(j) = std::atan2(b(n - 1 - j), b.head(n - 1 - j).norm());
  return theta;
}

Eigen::MatrixXd Transformation(const Eigen::VectorXd& b) {
  const int n = static_cast<int>(b.size());
  const double s = b(0) >= 0 ? 1.0 : -1.0;
  Eigen::VectorXd v = b;
  v(0) += s;
  const double beta = 2.0 / v.squaredNorm();
  Eigen::MatrixXd t = Eigen::MatrixXd::Identity(n, n) - beta * v * v.transpose();
  t.col(0) = b;
  return t;
}

// ---- J (22) ------------------------------------------------------------------------------------

ModeShapeCost::ModeShapeCost(const std::vector<Eigen::MatrixXcd>& lines, Side side) {
  for (const auto& h : lines) {
    lines_.push_back(side == Side::kInput ? Eigen::MatrixXcd(h) : Eigen::MatrixXcd(h.transpose()));
  }
  n_ = lines_.empty() ? 0 : static_cast<int>(lines_[0].cols());
  rows_ = lines_.empty() ? 0 : static_cast<int>(lines_[0].rows());
  b_.resize(n_);
  v_.resize(n_);
  hv_.resize(rows_);
}

double ModeShapeCost::operator()(const Eigen::VectorXd& theta) const {
  ShapeFromAnglesInto(theta.data(), n_, b_.data());
  return AtUnitShape(b_.data());
}

double ModeShapeCost::AtShape(const Eigen::VectorXd& b) const {
  b_ = b.normalized();
  return AtUnitShape(b_.data());
}

double ModeShapeCost::AtUnitShape(const double* b) const {
  // Columns l >= 2 of M = H [b, Q e_2, ..., Q e_n] with the Householder Q of Transformation():
  // H Q e_l = H e_l - beta v_l (H v), beta = 2 / |v|^2 = 1 / (1 + |b_1|) for a unit b.
  const double s = b[0] >= 0 ? 1.0 : -1.0;
  for (int j = 0; j < n_; ++j) v_(j) = b[j];
  v_(0) += s;
  const double beta = 1.0 / (1.0 + std::abs(b[0]));
  double j_cost = 0.0;
  for (const Eigen::MatrixXcd& line : lines_) {
    const Complex* data = line.data();  // column-major, rows_ x n_
    for (int k = 0; k < rows_; ++k) hv_(k) = 0.0;
    for (int l = 0; l < n_; ++l) {
      const Complex* column = data + static_cast<ptrdiff_t>(l) * rows_;
      for (int k = 0; k < rows_; ++k) hv_(k) += column[k] * v_(l);
    }
    for (int l = 1; l < n_; ++l) {
      const Complex* column = data + static_cast<ptrdiff_t>(l) * rows_;
      const double coefficient = beta * v_(l);
      for (int k = 0; k < rows_; ++k) j_cost += Abs(column[k] - coefficient * hv_(k));  // (22)
    }
  }
  return j_cost;
}

ga::NelderMeadOptions ModeShapeOptions::DefaultRefinement() {
  ga::NelderMeadOptions options;
  options.initial_step = 0.02;  // rad: about the GA's resolution after 20 generations
  options.x_tolerance = 1e-9;
  options.cost_tolerance = 0.0;
  options.max_evaluations = 600;
  return options;
}

ModeShapeEstimate EstimateModeShape(const ModeShapeCost& cost, const ModeShapeOptions& options) {
  ModeShapeEstimate estimate;
  const int n = cost.size();
  Eigen::VectorXd theta;
  if (n == 1) {
    theta.resize(0);
  } else {
    ga::Solve(options.ga, std::cref(cost), Eigen::VectorXd::Constant(n - 1, -kPi),
              Eigen::VectorXd::Constant(n - 1, kPi), &estimate.search);
    theta = estimate.search.x;
    if (options.refine && estimate.search.IsSolutionUsable()) {
      ga::NelderMead(options.nelder_mead, std::cref(cost), theta, {}, {}, &estimate.refinement);
      if (estimate.refinement.IsSolutionUsable() &&
          estimate.refinement.cost <= estimate.search.cost) {
        theta = estimate.refinement.x;
      }
      estimate.refined = true;
    }
  }
  estimate.shape = ShapeFromAngles(theta);
  if (estimate.shape(0) < 0) estimate.shape = -estimate.shape;
  estimate.angles_rad = AnglesFromShape(estimate.shape);
  estimate.cost = cost.AtShape(estimate.shape);
  estimate.cost_axis_aligned = kInf;
  for (int j = 0; j < n; ++j) {
    const double c = cost.AtShape(Eigen::VectorXd::Unit(n, j));
    if (c < estimate.cost_axis_aligned) {
      estimate.cost_axis_aligned = c;
      estimate.best_axis = j;
    }
  }
  return estimate;
}

// ---- lines -------------------------------------------------------------------------------------

ModeLines SelectLines(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXd& norm, double target_hz,
                      int lines) {
  const int grid = static_cast<int>(freq_hz.size());
  const int centre = frf::NearestIndex(freq_hz, target_hz);
  int top = centre;
  for (int k = std::max(0, centre - 2); k <= std::min(grid - 1, centre + 2); ++k) {
    if (norm(k) > norm(top)) top = k;
  }
  ModeLines selected;
  selected.peak_hz = freq_hz(top);
  if (top > 0 && top + 1 < grid && norm(top - 1) > 0 && norm(top + 1) > 0) {
    // The vertex of the parabola through (log f, log ||H||) at the three lines.
    const double x0 = std::log(freq_hz(top - 1)), x1 = std::log(freq_hz(top)),
                 x2 = std::log(freq_hz(top + 1));
    const double y0 = std::log(norm(top - 1)), y1 = std::log(norm(top)),
                 y2 = std::log(norm(top + 1));
    const double d01 = (y1 - y0) / (x1 - x0), d12 = (y2 - y1) / (x2 - x1);
    const double curvature = (d12 - d01) / (x2 - x0);
    if (curvature < 0) {
      // d01 is the slope at the midpoint of x0, x1: y'(x) = d01 + 2 curvature (x - (x0 + x1) / 2).
      const double vertex = 0.5 * (x0 + x1) - d01 / (2.0 * curvature);
      selected.peak_hz = std::exp(std::clamp(vertex, x0, x2));
    }
  }
  // The n lines nearest to the peak (in log f), in grid order.
  std::vector<int> order(grid);
  for (int k = 0; k < grid; ++k) order[k] = k;
  const double peak = selected.peak_hz;
  const int n = std::min(lines, grid);
  std::partial_sort(order.begin(), order.begin() + n, order.end(), [&](int a, int b) {
    return std::abs(std::log(freq_hz(a) / peak)) < std::abs(std::log(freq_hz(b) / peak));
  });
  selected.index.assign(order.begin(), order.begin() + n);
  std::sort(selected.index.begin(), selected.index.end());
  return selected;
}

std::vector<Eigen::MatrixXcd> RemoveBackground(std::vector<Eigen::MatrixXcd> lines) {
  if (lines.size() < 2) return lines;
  Eigen::MatrixXcd mean = Eigen::MatrixXcd::Zero(lines[0].rows(), lines[0].cols());
  for (const auto& h : lines) mean += h;
  mean /= static_cast<double>(lines.size());
  for (auto& h : lines) h -= mean;
  return lines;
}
}  // namespace servotune::mode_shape
