#include "servotune/sdk/lti/invariant_subspace.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

namespace servotune::lti {
namespace {

using Complex = std::complex<double>;

// Exchanges the diagonal entries k and k+1 of the upper triangular t by a Givens rotation G,
// t <- G^H t G and q <- q G. G's first column is the eigenvector [t12, t22 - t11] of the 2 x 2
// block for t22, so t22 moves to position k (LAPACK ztrexc for 1 x 1 blocks).
void SwapAdjacent(Eigen::MatrixXcd& t, Eigen::MatrixXcd& q, Eigen::Index k) {
  const Complex t11 = t(k, k), t22 = t(k + 1, k + 1), t12 = t(k, k + 1);
  const Complex v1 = t12, v2 = t22 - t11;
  const double r = std::hypot(std::abs(v1), std::abs(v2));
  if (r == 0.0) return;  // equal eigenvalues, no coupling: nothing to exchange
  const Complex c = v1 / r, s = v2 / r;
  Eigen::Matrix2cd g;
  g << c, -std::conj(s), s, std::conj(c);
  t.middleCols(k, 2) = t.middleCols(k, 2) * g;
  t.middleRows(k, 2) = g.adjoint() * t.middleRows(k, 2);
  q.middleCols(k, 2) = q.middleCols(k, 2) * g;
  t(k + 1, k) = 0.0;
}

}  // namespace

StatusOr<Eigen::MatrixXd> InvariantSubspace(const Eigen::MatrixXd& a,
                                            const EigenvalueSelector& selected) {
  if (a.rows() != a.cols())
    return InvalidArgument(
        "a", std::to_string(a.rows()) + " x " + std::to_string(a.cols()) + " is not square");
  const Eigen::Index n = a.rows();
  if (n == 0) return Eigen::MatrixXd(0, 0);
  Eigen::ComplexSchur<Eigen::MatrixXcd> schur(a.cast<Complex>());
  if (schur.info() != Eigen::Success)
    return Status(StatusCode::kFailed, "the complex Schur decomposition did not converge");
  Eigen::MatrixXcd t = schur.matrixT(), q = schur.matrixU();
  // Bubble every accepted eigenvalue up behind the ones already placed.
  Eigen::Index placed = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!selected(t(i, i))) continue;
    for (Eigen::Index j = i; j > placed; --j) SwapAdjacent(t, q, j - 1);
    ++placed;
  }
  if (placed == 0) return Eigen::MatrixXd(n, 0);
  // span(Q_k) is closed under conjugation exactly when [Re Q_k, Im Q_k] has rank k.
  Eigen::MatrixXd parts(n, 2 * placed);
  parts << q.leftCols(placed).real(), q.leftCols(placed).imag();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(parts, Eigen::ComputeThinU);
  const Eigen::VectorXd& sv = svd.singularValues();
  if (placed < sv.size() && sv[placed] > 1e-6 * sv[0]) {
    return InvalidArgument("eigenvalues", "the chosen " + std::to_string(placed) +
                                              " eigenvalues are not closed under conjugation");
  }
  return Eigen::MatrixXd(svd.matrixU().leftCols(placed));
}

StatusOr<BlockDiagonalForm> BlockDiagonalize(const Eigen::MatrixXd& a,
                                             const EigenvalueSelector& first) {
  auto v1 = InvariantSubspace(a, first);
  if (!v1.ok()) return v1.status();
  auto v2 = InvariantSubspace(a, [&](Complex z) { return !first(z); });
  if (!v2.ok()) return v2.status();
  BlockDiagonalForm form;
  form.k = static_cast<int>(v1->cols());
  form.t.resize(a.rows(), a.rows());
  form.t << *v1, *v2;
  if (form.t.size() > 0) {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(form.t);
    const Eigen::VectorXd& sv = svd.singularValues();
    if (!(sv[sv.size() - 1] > 1e-12 * sv[0])) {
      return Status(StatusCode::kFailed,
                    "the two parts of the spectrum share eigenvalues to working precision: "
                    "their invariant subspaces are not complementary");
    }
  }
  form.t_inverse = form.t.partialPivLu().inverse();
  const Eigen::MatrixXd blocks = form.t_inverse * a * form.t;
  form.a1 = blocks.topLeftCorner(form.k, form.k);
  form.a2 = blocks.bottomRightCorner(a.rows() - form.k, a.rows() - form.k);
  return form;
}

EigenvalueSelector InsideUnitCircle(double tolerance) {
  return [tolerance](Complex z) { return std::abs(z) <= 1.0 + tolerance; };
}

EigenvalueSelector InClosedLeftHalfPlane(double tolerance) {
  return [tolerance](Complex z) { return z.real() <= tolerance; };
}

}  // namespace servotune::lti
