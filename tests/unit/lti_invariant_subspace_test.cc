// Invariant subspaces from the reordered complex Schur form, and the real block diagonalisation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <complex>

#include "servotune/sdk/lti/invariant_subspace.h"

namespace servotune::lti {
namespace {

using Complex = std::complex<double>;

// A V = V (V^T A V) holds exactly when span(V) is A-invariant (V orthonormal).
double InvarianceResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& v) {
  return (a * v - v * (v.transpose() * a * v)).norm() / a.norm();
}

// A = S diag-blocks S^-1 with known eigenvalues: a complex pair -1 +- 3j, 0.5, 2 and a Jordan block
// at -4 (multiplicity 2), in a random-looking basis.
Eigen::MatrixXd Known() {
  Eigen::MatrixXd blocks = Eigen::MatrixXd::Zero(6, 6);
  blocks.block(0, 0, 2, 2) << -1, 3, -3, -1;
  blocks(2, 2) = 0.5;
  blocks(3, 3) = 2.0;
  blocks.block(4, 4, 2, 2) << -4, 1, 0, -4;
  Eigen::MatrixXd s(6, 6);
  s << 1, 0.2, -0.3, 0.5, 0.1, 0.7,  //
      0.4, 1, 0.6, -0.2, 0.3, -0.1,  //
      -0.5, 0.3, 1, 0.2, -0.6, 0.4,  //
      0.2, -0.7, 0.1, 1, 0.5, 0.3,   //
      0.6, 0.1, -0.4, 0.3, 1, -0.2,  //
      -0.1, 0.5, 0.2, -0.6, 0.4, 1;
  return s * blocks * s.inverse();
}

TEST(InvariantSubspace, SpansTheChosenEigenvaluesOnly) {
  const Eigen::MatrixXd a = Known();
  for (const auto& [name, selector, dim, expected] :
       {std::tuple{"pair", EigenvalueSelector([](Complex z) { return std::abs(z.imag()) > 1; }), 2,
                   std::vector<Complex>{{-1, 3}, {-1, -3}}},
        std::tuple{"jordan", EigenvalueSelector([](Complex z) { return z.real() < -3; }), 2,
                   std::vector<Complex>{{-4, 0}, {-4, 0}}},
        std::tuple{"unstable", InClosedLeftHalfPlane(), 4,
                   std::vector<Complex>{{-1, 3}, {-1, -3}, {-4, 0}, {-4, 0}}}}) {
    auto v = InvariantSubspace(a, selector);
    ASSERT_TRUE(v.ok()) << name << ": " << v.status().ToString();
    ASSERT_EQ(v->cols(), dim) << name;
    EXPECT_LT((v->transpose() * *v - Eigen::MatrixXd::Identity(dim, dim)).norm(), 1e-12) << name;
    EXPECT_LT(InvarianceResidual(a, *v), 1e-12) << name;
    // The restriction carries exactly the chosen eigenvalues (a Jordan block only to ~sqrt(eps)).
    const Eigen::MatrixXd restricted = v->transpose() * a * *v;
    Eigen::VectorXcd got = Eigen::EigenSolver<Eigen::MatrixXd>(restricted, false).eigenvalues();
    for (const Complex& want : expected) {
      Eigen::Index nearest = 0;
      const double d = (got.array() - want).abs().minCoeff(&nearest);
      EXPECT_LT(d, want.real() == -4 ? 1e-6 : 1e-10) << name;
      got[nearest] = 1e9;  // each expected eigenvalue claims one computed one
    }
  }
}

TEST(InvariantSubspace, RefusesHalfOfAConjugatePair) {
  auto v = InvariantSubspace(Known(), [](Complex z) { return z.imag() > 1; });
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.status().message().find("conjugation"), std::string::npos);
}

TEST(BlockDiagonalize, SeparatesStableFromUnstableDiscretePoles) {
  // Discrete poles 0.9, -0.5 +- 0.5j inside, -1.6 and 3 outside the unit circle.
  Eigen::MatrixXd blocks = Eigen::MatrixXd::Zero(5, 5);
  blocks(0, 0) = 0.9;
  blocks.block(1, 1, 2, 2) << -0.5, 0.5, -0.5, -0.5;
  blocks(3, 3) = -1.6;
  blocks(4, 4) = 3.0;
  Eigen::MatrixXd s = Known().topLeftCorner(5, 5) + 5.0 * Eigen::MatrixXd::Identity(5, 5);
  const Eigen::MatrixXd a = s * blocks * s.inverse();
  auto form = BlockDiagonalize(a, InsideUnitCircle());
  ASSERT_TRUE(form.ok()) << form.status().ToString();
  ASSERT_EQ(form->k, 3);
  EXPECT_LT((form->t * form->t_inverse - Eigen::MatrixXd::Identity(5, 5)).norm(), 1e-12);
  Eigen::MatrixXd rebuilt = Eigen::MatrixXd::Zero(5, 5);
  rebuilt.topLeftCorner(3, 3) = form->a1;
  rebuilt.bottomRightCorner(2, 2) = form->a2;
  EXPECT_LT((form->t * rebuilt * form->t_inverse - a).norm() / a.norm(), 1e-12);
  const Eigen::VectorXcd inside =
      Eigen::EigenSolver<Eigen::MatrixXd>(form->a1, false).eigenvalues();
  const Eigen::VectorXcd outside =
      Eigen::EigenSolver<Eigen::MatrixXd>(form->a2, false).eigenvalues();
  EXPECT_LT(inside.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(outside.cwiseAbs().minCoeff(), 1.0);
}

}  // namespace
}  // namespace servotune::lti
