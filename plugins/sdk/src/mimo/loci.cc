#include "servotune/sdk/mimo/loci.h"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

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

// |z| as sqrt(re^2 + im^2): std::abs goes through hypot, several times slower, and the loci are
// far from overflow.
double Modulus(Complex z) { return std::sqrt(std::norm(z)); }

// The angle in (-pi, pi].
double Wrap(double angle) { return angle - 2.0 * kPi * std::ceil((angle - kPi) / (2.0 * kPi)); }

// The member of {angle + 2 pi m} nearest to target.
double NearestBranch(double angle, double target) { return target + Wrap(angle - target); }

// The eigenvalues of every 2 x 2 matrix of a loop FRF at once (K x 2), as in LoopEigenvalues.
Eigen::ArrayXXcd EigenvaluesTwoByTwo(const frf::Frf& loop) {
  const auto a = loop.entry(0, 0), b = loop.entry(0, 1), c = loop.entry(1, 0), d = loop.entry(1, 1);
  const Eigen::ArrayXcd half_trace = 0.5 * (a + d);
  const Eigen::ArrayXcd det = a * d - b * c;
  const Eigen::ArrayXcd root = (half_trace * half_trace - det).sqrt();
  Eigen::ArrayXXcd z(loop.points(), 2);
  z.col(0) =
      ((half_trace.conjugate() * root).real() >= 0.0).select(half_trace + root, half_trace - root);
  z.col(1) = (z.col(0) == Complex(0.0)).select(Complex(0.0), det / z.col(0));
  return z;
}

// The eigenvalues of every matrix of a square loop FRF (K x n), in LoopEigenvalues' order.
Eigen::ArrayXXcd AllEigenvalues(const frf::Frf& loop) {
  const int n = loop.outputs;
  if (n == 1) return loop.values;
  if (n == 2) return EigenvaluesTwoByTwo(loop);
  Eigen::ArrayXXcd z(loop.points(), n);
  Eigen::MatrixXcd m(n, n);
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> solver(n);
  for (int k = 0; k < loop.points(); ++k) {
    internal::MatrixAt(loop, k, &m);
    z.row(k) = solver.compute(m, false).eigenvalues().transpose();
  }
  return z;
}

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
  const Eigen::ArrayXXcd z = AllEigenvalues(loop);
  CharacteristicLoci loci{loop.freq_hz, Eigen::ArrayXXcd(points, n)};
  loci.eigenvalues.row(0) = z.row(0);
  const Eigen::ArrayXd log_f = loop.freq_hz.log();
  Eigen::ArrayXcd predicted(n);
  Eigen::MatrixXd cost(n, n);
  for (int k = 1; k < points; ++k) {
    if (n == 1) {
      loci.eigenvalues(k, 0) = z(k, 0);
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
    if (n == 2) {
      // Two loci: keep the order or swap, whichever is nearer the prediction.
      const double keep = Modulus(z(k, 0) - predicted[0]) + Modulus(z(k, 1) - predicted[1]);
      const double swap = Modulus(z(k, 1) - predicted[0]) + Modulus(z(k, 0) - predicted[1]);
      loci.eigenvalues.row(k) = keep <= swap ? z.row(k) : z.row(k).reverse().eval();
      continue;
    }
    for (int locus = 0; locus < n; ++locus)
      for (int e = 0; e < n; ++e) cost(locus, e) = Modulus(z(k, e) - predicted[locus]);
    const std::vector<int> eigenvalue_of_locus = internal::MinimumCostAssignment(cost);
    for (int locus = 0; locus < n; ++locus)
      loci.eigenvalues(k, locus) = z(k, eigenvalue_of_locus[locus]);
  }
  return loci;
}

StatusOr<std::vector<LoopMargins>> LociMargins(const CharacteristicLoci& loci) {
  std::vector<LoopMargins> margins;
  for (Eigen::Index i = 0; i < loci.eigenvalues.cols(); ++i) {
    StatusOr<LoopMargins> locus = SisoMargins(loci.freq_hz, loci.eigenvalues.col(i));
    if (!locus.ok()) return locus.status().WithFieldPrefix("loci[" + std::to_string(i) + "]");
    margins.push_back(std::move(locus).value());
  }
  return margins;
}

GridMinimum LociDistanceToCircle(const CharacteristicLoci& loci, Complex centre, double radius) {
  GridMinimum best;
  if (loci.eigenvalues.size() == 0) return best;
  Eigen::Index k = 0, locus = 0;
  best.value = std::sqrt((loci.eigenvalues - centre).abs2().minCoeff(&k, &locus)) - radius;
  best.freq_hz = loci.freq_hz[k];
  best.index = static_cast<int>(k);
  best.channel = static_cast<int>(locus);
  return best;
}

GridMinimum LociDistanceToPoint(const CharacteristicLoci& loci, Complex point) {
  return LociDistanceToCircle(loci, point, 0.0);
}

StatusOr<GridMinimum> MinimumLociDistance(const frf::Frf& loop, Complex centre, double radius) {
  if (Status s = internal::CheckSquare(loop, "loop"); !s.ok()) return s;
  if (Status s = CheckFinite(loop, "loop"); !s.ok()) return s;
  if (!std::isfinite(radius) || radius < 0.0)
    return InvalidArgument("radius", Number(radius) + " is not a finite radius >= 0");
  return LociDistanceToCircle(CharacteristicLoci{loop.freq_hz, AllEigenvalues(loop)}, centre,
                              radius);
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
  Eigen::ArrayXcd return_difference(points);
  if (n == 1) {
    return_difference = 1.0 + loop.values.col(0);
  } else if (n == 2) {
    return_difference =
        (1.0 + loop.entry(0, 0)) * (1.0 + loop.entry(1, 1)) - loop.entry(0, 1) * loop.entry(1, 0);
  } else {
    Eigen::MatrixXcd m(n, n);
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(n);
    for (int k = 0; k < points; ++k) {
      internal::MatrixAt(loop, k, &m);
      m += identity;
      return_difference[k] = lu.compute(m).determinant();
    }
  }
  for (int k = 0; k < points; ++k) {
    const Complex d = return_difference[k];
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
