#include "servotune/sdk/mimo/loci.h"

#include <cmath>
#include <numbers>

#include "mimo/assignment.h"
#include "mimo/check.h"

namespace servotune::mimo {

namespace {

constexpr double kPi = std::numbers::pi;

Status CheckFinite(const frf::Frf& loop, const std::string& name) {
  for (int k = 0; k < loop.points(); ++k)
    for (int c = 0; c < loop.values.cols(); ++c)
      if (!std::isfinite(loop.values(k, c).real()) || !std::isfinite(loop.values(k, c).imag()))
        return InvalidArgument(
            internal::PointField(name, k),
            internal::AtHz(loop.freq_hz[k]) + "entry " + std::to_string(c) + " is not finite");
  return Status::Ok();
}

// The angle in (-pi, pi].
double Wrap(double angle) { return angle - 2.0 * kPi * std::ceil((angle - kPi) / (2.0 * kPi)); }

// The member of {angle + 2 pi m} nearest to target.
double NearestBranch(double angle, double target) { return target + Wrap(angle - target); }

}  // namespace

Eigen::VectorXcd LoopEigenvalues(const Eigen::MatrixXcd& loop) {
  const Eigen::Index n = loop.rows();
  if (n == 1) return loop.col(0);
  if (n == 2) {
    // Roots of z^2 - tr z + det; the root with the larger modulus first, the other from
    // det / z1, which avoids cancellation.
    const Complex half_trace = 0.5 * (loop(0, 0) + loop(1, 1));
    const Complex det = loop(0, 0) * loop(1, 1) - loop(0, 1) * loop(1, 0);
    const Complex root = std::sqrt(half_trace * half_trace - det);
    const Complex z1 =
        std::real(std::conj(half_trace) * root) >= 0.0 ? half_trace + root : half_trace - root;
    Eigen::VectorXcd z(2);
    z << z1, (z1 == Complex(0.0) ? Complex(0.0) : det / z1);
    return z;
  }
  return Eigen::ComplexEigenSolver<Eigen::MatrixXcd>(loop, false).eigenvalues();
}

StatusOr<CharacteristicLoci> TrackCharacteristicLoci(const frf::Frf& loop) {
  if (Status s = internal::CheckSquare(loop, "loop"); !s.ok()) return s;
  if (Status s = internal::CheckGrid(loop.freq_hz, "loop.freq_hz"); !s.ok()) return s;
  if (Status s = CheckFinite(loop, "loop"); !s.ok()) return s;
  const int n = loop.outputs;
  const int points = loop.points();
  CharacteristicLoci loci{loop.freq_hz, Eigen::ArrayXXcd(points, n)};
  const Eigen::ArrayXd log_f = loop.freq_hz.log();
  Eigen::VectorXcd predicted(n);
  Eigen::MatrixXd cost(n, n);
  for (int k = 0; k < points; ++k) {
    const Eigen::VectorXcd z = LoopEigenvalues(loop.at(k));
    if (k == 0 || n == 1) {
      loci.eigenvalues.row(k) = z.transpose();
      continue;
    }
    if (k == 1) {
      predicted = loci.eigenvalues.row(0).transpose();
    } else {
      // Linear extrapolation in log f from points k-2 and k-1.
      const double step = (log_f[k] - log_f[k - 1]) / (log_f[k - 1] - log_f[k - 2]);
      predicted = (loci.eigenvalues.row(k - 1) +
                   step * (loci.eigenvalues.row(k - 1) - loci.eigenvalues.row(k - 2)))
                      .transpose();
    }
    for (int locus = 0; locus < n; ++locus)
      for (int e = 0; e < n; ++e) cost(locus, e) = std::abs(z[e] - predicted[locus]);
    const std::vector<int> eigenvalue_of_locus = internal::MinimumCostAssignment(cost);
    for (int locus = 0; locus < n; ++locus)
      loci.eigenvalues(k, locus) = z[eigenvalue_of_locus[locus]];
  }
  return loci;
}

GridMinimum LociDistanceToCircle(const CharacteristicLoci& loci, Complex centre, double radius) {
  GridMinimum best;
  for (Eigen::Index i = 0; i < loci.eigenvalues.cols(); ++i)
    for (Eigen::Index k = 0; k < loci.eigenvalues.rows(); ++k) {
      const double d = std::abs(loci.eigenvalues(k, i) - centre) - radius;
      if (d < best.value) best = {d, loci.freq_hz[k], static_cast<int>(k), static_cast<int>(i)};
    }
  return best;
}

GridMinimum LociDistanceToPoint(const CharacteristicLoci& loci, Complex point) {
  return LociDistanceToCircle(loci, point, 0.0);
}

StatusOr<GridMinimum> MinimumLociDistance(const frf::Frf& loop, Complex centre, double radius) {
  if (Status s = internal::CheckSquare(loop, "loop"); !s.ok()) return s;
  if (!std::isfinite(radius) || radius < 0.0)
    return InvalidArgument("radius", internal::DoubleText(radius) + " is not a finite radius >= 0");
  GridMinimum best;
  for (int k = 0; k < loop.points(); ++k) {
    const Eigen::VectorXcd z = LoopEigenvalues(loop.at(k));
    for (int e = 0; e < z.size(); ++e) {
      const double d = std::abs(z[e] - centre) - radius;
      if (d < best.value) best = {d, loop.freq_hz[k], k, e};
    }
  }
  return best;
}

StatusOr<NyquistResult> NyquistStability(const frf::Frf& loop, const NyquistOptions& options) {
  if (Status s = internal::CheckSquare(loop, "loop", 2); !s.ok()) return s;
  if (Status s = internal::CheckGrid(loop.freq_hz, "loop.freq_hz"); !s.ok()) return s;
  if (Status s = CheckFinite(loop, "loop"); !s.ok()) return s;
  if (options.open_loop_unstable_poles < 0)
    return InvalidArgument("options.open_loop_unstable_poles",
                           std::to_string(options.open_loop_unstable_poles) + " is negative");
  if (options.poles_at_origin < -1)
    return InvalidArgument(
        "options.poles_at_origin",
        std::to_string(options.poles_at_origin) + " is neither a count >= 0 nor -1 (estimate)");
  const int n = loop.outputs;
  const int points = loop.points();
  const Eigen::MatrixXcd identity = Eigen::MatrixXcd::Identity(n, n);
  NyquistResult result;

  int poles_at_origin = options.poles_at_origin;
  if (poles_at_origin < 0) {
    // det L ~ c / (j w)^p at the low end of the grid.
    const double slope = (std::log(std::abs(loop.at(1).determinant())) -
                          std::log(std::abs(loop.at(0).determinant()))) /
                         (std::log(loop.freq_hz[1]) - std::log(loop.freq_hz[0]));
    poles_at_origin = std::isfinite(slope) ? std::max(0, static_cast<int>(std::lround(-slope))) : 0;
  }
  result.poles_at_origin = poles_at_origin;

  // Winding of det(I + L) = prod_i (1 + lambda_i) along the positive-frequency grid.
  double phase_change = 0.0;
  double previous_arg = 0.0;
  double first_arg = 0.0;
  for (int k = 0; k < points; ++k) {
    const Complex d = (identity + loop.at(k)).determinant();
    const double magnitude = std::abs(d);
    if (magnitude < result.min_return_difference.value)
      result.min_return_difference = {magnitude, loop.freq_hz[k], k, -1};
    const double arg = std::arg(d);
    if (k == 0) {
      first_arg = arg;
    } else {
      phase_change += Wrap(arg - previous_arg);
    }
    previous_arg = arg;
  }
  // Close the contour: the negative frequencies mirror the positive ones (same angle change), the
  // indentation around s = 0 turns by about -p pi between conj d(j w_0) and d(j w_0), and the arc
  // at infinity returns the short way from d(j w_K) to conj d(j w_K).
  const double indentation = NearestBranch(2.0 * first_arg, -kPi * poles_at_origin);
  const double arc_at_infinity = Wrap(-2.0 * previous_arg);
  const double total = 2.0 * phase_change + indentation + arc_at_infinity;
  result.encirclements = static_cast<int>(std::lround(total / (2.0 * kPi)));
  // Clockwise contour: Z = P_ol + N_clockwise = P_ol - N_anticlockwise.
  result.closed_loop_unstable_poles = options.open_loop_unstable_poles - result.encirclements;
  result.stable =
      result.closed_loop_unstable_poles == 0 && result.min_return_difference.value > 0.0;
  return result;
}

}  // namespace servotune::mimo
