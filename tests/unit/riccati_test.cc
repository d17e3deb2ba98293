// The riccati module: the ordered real Schur form, the Lyapunov solver and the CARE solver against
// closed forms (the scalar equation, the double integrator's LQ solution) and against equations
// built around a chosen solution.
#include <gtest/gtest.h>

#include <cmath>

#include "pseudorandom_matrix.h"
#include "servotune/sdk/riccati/care.h"
#include "servotune/sdk/riccati/lyapunov.h"
#include "servotune/sdk/riccati/ordered_schur.h"

namespace servotune::riccati {
namespace {

Eigen::MatrixXd Pseudorandom(int rows, int cols, unsigned seed) {
  return testing::PseudorandomMatrix(rows, cols, seed);
}

TEST(OrderedSchur, StableEigenvaluesLeadAndTheFormIsExact) {
  Eigen::MatrixXd m = Pseudorandom(9, 9, 7) * 3.0;
  StatusOr<OrderedSchur> s = OrderedRealSchur(m, SchurRegion::kOpenLeftHalfPlane);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  const Eigen::VectorXcd all = Eigen::EigenSolver<Eigen::MatrixXd>(m, false).eigenvalues();
  const int stable = static_cast<int>((all.real().array() < 0.0).count());
  EXPECT_EQ(s->selected, stable);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(s->eigenvalues[i].real() < 0.0, i < stable) << i;
  EXPECT_LT((s->u.transpose() * s->u - Eigen::MatrixXd::Identity(9, 9)).norm(), 1e-13);
  EXPECT_LT((s->u * s->t * s->u.transpose() - m).norm() / m.norm(), 1e-14);
  // Quasi upper triangular: nothing below the first subdiagonal.
  for (int j = 0; j < 9; ++j)
    for (int i = j + 2; i < 9; ++i) EXPECT_EQ(s->t(i, j), 0.0);
}

TEST(OrderedSchur, InsideTheUnitCircle) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(3, 3);
  m.diagonal() << 2.0, 0.5, -0.9;
  StatusOr<OrderedSchur> s = OrderedRealSchur(m, SchurRegion::kInsideUnitCircle);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->selected, 2);
  EXPECT_NEAR(std::abs(s->eigenvalues[2].real()), 2.0, 1e-15);
}

TEST(Lyapunov, SolvesAStableEquation) {
  Eigen::MatrixXd a = Pseudorandom(8, 8, 3);
  a.diagonal().array() -= 4.0;  // Gershgorin: stable
  const Eigen::MatrixXd x_true = [] {
    Eigen::MatrixXd r = Pseudorandom(8, 8, 11);
    return Eigen::MatrixXd(r * r.transpose() + Eigen::MatrixXd::Identity(8, 8));
  }();
  const Eigen::MatrixXd q = -(a.transpose() * x_true + x_true * a);
  StatusOr<Eigen::MatrixXd> x = SolveLyapunov(a, q);
  ASSERT_TRUE(x.ok()) << x.status().ToString();
  EXPECT_LT((*x - x_true).norm() / x_true.norm(), 1e-13);
}

TEST(Lyapunov, RefusesASingularEquation) {
  Eigen::MatrixXd a(2, 2);
  a << 0.0, 1.0, -1.0, 0.0;  // eigenvalues +-j: lambda_1 + lambda_2 = 0
  StatusOr<Eigen::MatrixXd> x = SolveLyapunov(a, Eigen::MatrixXd::Identity(2, 2));
  EXPECT_FALSE(x.ok());
}

TEST(Care, ScalarEquationHasTheClosedForm) {
  // 2 a x - g x^2 + q = 0, stabilising root x = (a + sqrt(a^2 + g q)) / g.
  for (const double a : {-3.0, 0.0, 2.5}) {
    const double g = 0.7, q = 4.0;
    Eigen::MatrixXd am(1, 1), gm(1, 1), qm(1, 1);
    am << a;
    gm << g;
    qm << q;
    CareSummary summary;
    StatusOr<Eigen::MatrixXd> x = SolveCare(am, gm, qm, {}, &summary);
    ASSERT_TRUE(x.ok()) << x.status().ToString();
    const double expected = (a + std::sqrt(a * a + g * q)) / g;
    EXPECT_NEAR((*x)(0, 0), expected, 1e-14 * expected);
    EXPECT_TRUE(summary.converged);
    EXPECT_LT(summary.closed_loop_abscissa, 0.0);
  }
}

TEST(Care, DoubleIntegratorLqHasTheKnownSolution) {
  // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: X = [sqrt 3, 1; 1, sqrt 3].
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << 0.0, 1.0, 0.0, 0.0;
  b << 0.0, 1.0;
  StatusOr<Eigen::MatrixXd> x = SolveCare(a, b * b.transpose(), Eigen::MatrixXd::Identity(2, 2));
  ASSERT_TRUE(x.ok()) << x.status().ToString();
  Eigen::MatrixXd expected(2, 2);
  expected << std::sqrt(3.0), 1.0, 1.0, std::sqrt(3.0);
  EXPECT_LT((*x - expected).norm(), 1e-14);
}

// An equation built around a chosen X: A = A_cl + G X with A_cl stable, then
// Q = -(A_cl^T X + X A_cl + X G X) makes X its stabilising solution (A - G X = A_cl).
TEST(Care, RecoversTheSolutionAnEquationWasBuiltAround) {
  const int n = 12;
  Eigen::MatrixXd a_cl = Pseudorandom(n, n, 5) * 2.0;
  a_cl.diagonal().array() -= 8.0;
  const Eigen::MatrixXd r = Pseudorandom(n, n, 17);
  const Eigen::MatrixXd x_true = r * r.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd b = Pseudorandom(n, 3, 23);
  const Eigen::MatrixXd g = b * b.transpose();
  const Eigen::MatrixXd a = a_cl + g * x_true;
  Eigen::MatrixXd q = -(a_cl.transpose() * x_true + x_true * a_cl + x_true * g * x_true);
  q = 0.5 * (q + q.transpose());
  for (const bool scale : {false, true}) {
    CareOptions options;
    options.scale = scale;
    options.max_refinement_steps = 0;
    CareSummary summary;
    StatusOr<Eigen::MatrixXd> x = SolveCare(a, g, q, options, &summary);
    ASSERT_TRUE(x.ok()) << x.status().ToString();
    EXPECT_LT((*x - x_true).norm() / x_true.norm(), 1e-11) << "scale " << scale;
    EXPECT_LT(summary.relative_residual, 1e-13) << summary.FullReport();
    EXPECT_NEAR(summary.closed_loop_abscissa,
                Eigen::EigenSolver<Eigen::MatrixXd>(a_cl, false).eigenvalues().real().maxCoeff(),
                1e-9);
  }
}

TEST(Care, NewtonRefinementDoesNotMakeTheResidualWorse) {
  const int n = 10;
  Eigen::MatrixXd a = Pseudorandom(n, n, 41) * 50.0;  // badly scaled against G and Q
  const Eigen::MatrixXd b = Pseudorandom(n, 2, 43) * 1e-3;
  const Eigen::MatrixXd c = Pseudorandom(2, n, 47) * 1e3;
  CareOptions plain;
  plain.max_refinement_steps = 0;
  CareSummary s0, s1;
  StatusOr<Eigen::MatrixXd> x0 = SolveCare(a, b * b.transpose(), c.transpose() * c, plain, &s0);
  StatusOr<Eigen::MatrixXd> x1 = SolveCare(a, b * b.transpose(), c.transpose() * c, {}, &s1);
  ASSERT_TRUE(x0.ok() && x1.ok());
  EXPECT_LE(s1.relative_residual, s0.relative_residual);
  EXPECT_LT(s1.relative_residual, 1e-12) << s1.FullReport();
}

TEST(Care, NoStabilisingSolutionIsAFailureNotAResult) {
  // An integrator that G cannot reach and Q does not see: H has a double eigenvalue at 0.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(1, 1), zero = Eigen::MatrixXd::Zero(1, 1);
  CareSummary summary;
  StatusOr<Eigen::MatrixXd> x = SolveCare(a, zero, zero, {}, &summary);
  ASSERT_FALSE(x.ok());
  EXPECT_EQ(x.status().code(), StatusCode::kFailed);
  EXPECT_EQ(summary.termination, "numerical_failure");
}

TEST(Care, RefusesAnAsymmetricWeight) {
  Eigen::MatrixXd a = -Eigen::MatrixXd::Identity(2, 2), g = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd q(2, 2);
  q << 1.0, 0.5, 0.0, 1.0;
  StatusOr<Eigen::MatrixXd> x = SolveCare(a, g, q);
  ASSERT_FALSE(x.ok());
  EXPECT_EQ(x.status().field(), "Q");
}

}  // namespace
}  // namespace servotune::riccati
