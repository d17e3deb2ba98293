#include "servotune/sdk/mimo/interaction.h"

#include <cmath>

#include "mimo/check.h"

namespace servotune::mimo {

namespace {

Status AtPoint(const Status& s, double freq_hz) {
  return StatusAt(s.code(), s.field(), internal::AtHz(freq_hz) + s.message());
}

}  // namespace

namespace {

// (7.16) into a preallocated m; returns the first column whose diagonal entry is zero or not
// finite, or -1.
Eigen::Index FillInteractionMatrix(const Eigen::MatrixXcd& p, Eigen::MatrixXd* m) {
  const Eigen::Index n = p.rows();
  for (Eigen::Index col = 0; col < n; ++col) {
    const double diagonal = std::abs(p(col, col));
    if (!(diagonal > 0.0) || !std::isfinite(diagonal)) return col;
    // (7.16): M_lm = |P_lm / P_mm|, l != m
    m->col(col) = p.col(col).cwiseAbs() / diagonal;
    (*m)(col, col) = 0.0;
  }
  return -1;
}

Status ZeroDiagonal(const std::string& name, Eigen::Index col, const std::complex<double>& value) {
  return InvalidArgument(name + "(" + std::to_string(col) + "," + std::to_string(col) + ")",
                         "diagonal entry of modulus " + Number(std::abs(value)) +
                             ": the interaction matrix divides by it");
}

}  // namespace

StatusOr<Eigen::MatrixXd> InteractionMatrix(const Eigen::MatrixXcd& p, const std::string& name) {
  const Eigen::Index n = p.rows();
  if (n == 0 || p.cols() != n)
    return InvalidArgument(name, "is " + std::to_string(p.rows()) + " x " +
                                     std::to_string(p.cols()) + ", a square matrix is needed");
  Eigen::MatrixXd m(n, n);
  if (const Eigen::Index bad = FillInteractionMatrix(p, &m); bad >= 0)
    return ZeroDiagonal(name, bad, p(bad, bad));
  return m;
}

double PerronRoot(const Eigen::MatrixXd& nonnegative) {
  const Eigen::Index n = nonnegative.rows();
  if (n == 0) return 0.0;
  if (n == 1) return std::abs(nonnegative(0, 0));
  if (n == 2) {
    // Eigenvalues of [a b; c d]: (a + d)/2 +- sqrt(((a - d)/2)^2 + b c), real for b c >= 0.
    const double half_sum = 0.5 * (nonnegative(0, 0) + nonnegative(1, 1));
    const double half_diff = 0.5 * (nonnegative(0, 0) - nonnegative(1, 1));
    return half_sum + std::sqrt(half_diff * half_diff + nonnegative(0, 1) * nonnegative(1, 0));
  }
  return Eigen::EigenSolver<Eigen::MatrixXd>(nonnegative, false)
      .eigenvalues()
      .cwiseAbs()
      .maxCoeff();
}

StatusOr<double> InteractionIndex(const Eigen::MatrixXcd& p, const std::string& name) {
  auto m = InteractionMatrix(p, name);
  if (!m.ok()) return m.status();
  return PerronRoot(*m);
}

StatusOr<Eigen::ArrayXd> InteractionIndex(const frf::Frf& plant) {
  if (Status s = internal::CheckSquare(plant, "plant"); !s.ok()) return s;
  const int n = plant.outputs;
  Eigen::ArrayXd lambda(plant.points());
  if (n == 1) return Eigen::ArrayXd(Eigen::ArrayXd::Zero(plant.points()));
  if (n == 2) {
    // sqrt(|p12 p21| / |p11 p22|) over the whole grid, checked for a zero diagonal afterwards.
    const Eigen::ArrayXd diagonal = plant.entry(0, 0).abs() * plant.entry(1, 1).abs();
    lambda = (plant.entry(0, 1).abs() * plant.entry(1, 0).abs() / diagonal).sqrt();
    if ((diagonal > 0.0).all() && lambda.isFinite().all()) return lambda;
  }
  Eigen::MatrixXcd p(n, n);
  Eigen::MatrixXd m(n, n);
  for (int k = 0; k < plant.points(); ++k) {
    internal::MatrixAt(plant, k, &p);
    if (const Eigen::Index bad = FillInteractionMatrix(p, &m); bad >= 0)
      return AtPoint(ZeroDiagonal(internal::PointField("plant", k), bad, p(bad, bad)),
                     plant.freq_hz[k]);
    lambda[k] = PerronRoot(m);
  }
  return lambda;
}

StatusOr<Eigen::ArrayXXcd> DiagonalLoopGain(const frf::Frf& plant, const frf::Frf& controller) {
  if (Status s = internal::CheckSquare(plant, "plant"); !s.ok()) return s;
  if (Status s = internal::CheckSquare(controller, "controller"); !s.ok()) return s;
  if (controller.outputs != plant.outputs)
    return InvalidArgument("controller", "is " + std::to_string(controller.outputs) + " x " +
                                             std::to_string(controller.inputs) + ", the plant is " +
                                             std::to_string(plant.outputs) + " x " +
                                             std::to_string(plant.inputs));
  if (Status s = internal::CheckSameGrid(plant, "plant", controller, "controller"); !s.ok())
    return s;
  const int n = plant.outputs;
  Eigen::ArrayXXcd loop(plant.points(), n);
  for (int l = 0; l < n; ++l) loop.col(l) = plant.entry(l, l) * controller.entry(l, l);
  return loop;
}

StatusOr<Eigen::ArrayXXd> GeneralizedGershgorinRadius(const frf::Frf& plant,
                                                      const frf::Frf& controller) {
  auto loop = DiagonalLoopGain(plant, controller);
  if (!loop.ok()) return loop.status();
  auto lambda = InteractionIndex(plant);
  if (!lambda.ok()) return lambda.status();
  // (1.11): r_l = lambda |P_ll C_ll|
  return Eigen::ArrayXXd(loop->abs().colwise() * (*lambda));
}

StatusOr<Eigen::ArrayXXd> GershgorinRadius(const frf::Frf& loop, GershgorinSide side) {
  if (Status s = internal::CheckSquare(loop, "loop"); !s.ok()) return s;
  const int n = loop.outputs;
  Eigen::ArrayXXd radius = Eigen::ArrayXXd::Zero(loop.points(), n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      radius.col(i) +=
          side == GershgorinSide::kRows ? loop.entry(i, j).abs() : loop.entry(j, i).abs();
    }
  return radius;
}

StatusOr<GridMinimum> GershgorinClearance(const Eigen::ArrayXd& freq_hz,
                                          const Eigen::ArrayXXcd& diagonal_loop,
                                          const Eigen::ArrayXXd& radius) {
  if (diagonal_loop.rows() != freq_hz.size())
    return InvalidArgument("diagonal_loop", "has " + std::to_string(diagonal_loop.rows()) +
                                                " rows, the grid has " +
                                                std::to_string(freq_hz.size()) + " points");
  if (radius.rows() != diagonal_loop.rows() || radius.cols() != diagonal_loop.cols())
    return InvalidArgument("radius", "is " + std::to_string(radius.rows()) + " x " +
                                         std::to_string(radius.cols()) + ", diagonal_loop is " +
                                         std::to_string(diagonal_loop.rows()) + " x " +
                                         std::to_string(diagonal_loop.cols()));
  GridMinimum best;
  const Eigen::ArrayXXd clearance = (diagonal_loop + 1.0).abs() - radius;
  for (Eigen::Index l = 0; l < clearance.cols(); ++l)
    for (Eigen::Index k = 0; k < clearance.rows(); ++k)
      if (clearance(k, l) < best.value) {
        best.value = clearance(k, l);
        best.freq_hz = freq_hz[k];
        best.index = static_cast<int>(k);
        best.channel = static_cast<int>(l);
      }
  return best;
}

}  // namespace servotune::mimo
