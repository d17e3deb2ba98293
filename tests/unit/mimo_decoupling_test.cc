// ALIGN and static real decoupling (M 1.2.2, B Prop. 6), SVD directions (B Def. 4).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "servotune/sdk/mimo/decoupling.h"

namespace servotune::mimo {
namespace {

using C = std::complex<double>;
constexpr double kPi = std::numbers::pi;

Eigen::MatrixXd RealWithPositiveLargestEntries() {
  Eigen::MatrixXd a(3, 3);
  a << 2.0, -0.3, 0.1,  //
      -0.5, -1.5, 0.7,  //
      0.4, 0.2, -0.6;
  // Largest-modulus entry per column: 2.0, -1.5, 0.7 -> flip column 1 so each is positive.
  a.col(1) = -a.col(1);
  return a;
}

TEST(MimoAlign, ComplexScalarTimesRealMatrixIsRecovered) {
  const Eigen::MatrixXd a = RealWithPositiveLargestEntries();
  const C c = std::polar(2.5, 0.7);
  for (AlignPhase phase : {AlignPhase::kPerColumn, AlignPhase::kCommon}) {
    const RealApproximation r = Align(c * a.cast<C>(), phase);
    EXPECT_LT((r.matrix - std::abs(c) * a).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT(r.column_residual.maxCoeff(), 1e-13);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(std::remainder(r.theta_rad[i] + 0.7, 2.0 * kPi), 0.0, 1e-13);
  }
  // Per column: each column may carry its own phase and still comes back real.
  Eigen::MatrixXcd turned = a.cast<C>();
  for (int i = 0; i < 3; ++i) turned.col(i) *= std::polar(1.0 + i, 0.4 - 1.1 * i);
  const RealApproximation r = Align(turned);
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((r.matrix.col(i) - (1.0 + i) * a.col(i)).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(MimoAlign, ClosedFormTurnIsOptimalAgainstAScan) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  Eigen::MatrixXcd z(4, 3);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) z(i, j) = C(g(rng), g(rng));
  const RealApproximation r = Align(z);
  for (int j = 0; j < 3; ++j) {
    // Brute force over theta in [0, pi): min ||Im(z e^{j theta})||.
    double best = 1e300;
    const int steps = 200000;
    for (int t = 0; t < steps; ++t) {
      const double theta = kPi * t / steps;
      best = std::min(best, (z.col(j) * std::polar(1.0, theta)).imag().norm());
    }
    EXPECT_NEAR(r.column_residual[j], best, 1e-8);
    EXPECT_LE(r.column_residual[j], best + 1e-15);
    // K is the real part of the turned column, and the residual its distance.
    const Eigen::VectorXcd turned = z.col(j) * std::polar(1.0, r.theta_rad[j]);
    EXPECT_LT((turned.real() - r.matrix.col(j)).norm(), 1e-14);
    EXPECT_NEAR((turned - r.matrix.col(j).cast<C>()).norm(), r.column_residual[j], 1e-14);
  }
}

// A 2-DOF motion system (B Def. 8): P(s) = B_rb / s^2 + b c^T / (s^2 + 2 zeta w s + w^2).
Eigen::MatrixXcd MotionPlant(double f_hz) {
  const C s(0.0, 2.0 * kPi * f_hz);
  Eigen::Matrix2d rigid;
  rigid << 3.0, 1.2, 0.8, 2.0;
  Eigen::Matrix2d flexible;
  flexible << 0.5, -0.5, 0.4, -0.4;
  const double w = 2.0 * kPi * 150.0;
  return rigid.cast<C>() / (s * s) +
         flexible.cast<C>() * 1e4 / (s * s + 2.0 * 0.02 * w * s + w * w);
}

double OffDiagonalRatio(const Eigen::MatrixXcd& m) {
  return (m.cwiseAbs().sum() - m.diagonal().cwiseAbs().sum()) / m.diagonal().cwiseAbs().sum();
}

TEST(MimoDecoupling, RigidBodyPlantIsDiagonalisedExactly) {
  Eigen::Matrix2d b;
  b << 3.0, 1.2, 0.8, 2.0;
  const double f0 = 10.0;
  const C s(0.0, 2.0 * kPi * f0);
  const Eigen::MatrixXcd p = b.cast<C>() / (s * s);
  for (DecouplingMethod method :
       {DecouplingMethod::kRealApproximationSvd, DecouplingMethod::kAlignedComplexSvd}) {
    const StaticDecoupling d = StaticRealDecoupling(p, method);
    EXPECT_LT(OffDiagonalRatio(d.decoupled), 1e-12);
    // The singular values of B / w0^2.
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(b).singularValues() / std::norm(s);
    EXPECT_LT((d.singular_values - sv).cwiseAbs().maxCoeff(), 1e-12 * sv[0]);
    // Real orthogonal transformations.
    EXPECT_LT((d.t_u.transpose() * d.t_u - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(),
              1e-12);
    EXPECT_LT((d.t_y * d.t_y.transpose() - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(),
              1e-12);
  }
}

TEST(MimoDecoupling, FrfAtAFrequencyDecouplesTheRigidBodyRange) {
  Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(200, 0.0, 3.0).unaryExpr([](double e) {
    return std::pow(10.0, e);
  });
  frf::Frf plant(f, 2, 2);
  for (int k = 0; k < plant.points(); ++k) plant.set(k, MotionPlant(f[k]));
  auto d = StaticRealDecoupling(plant, 5.0);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_NEAR(std::log(d->freq_hz / 5.0), 0.0, 0.5 * std::log(f[1] / f[0]) + 1e-12);
  const Eigen::MatrixXcd p0 = plant.at(d->index);
  EXPECT_GT(OffDiagonalRatio(p0), 0.3);
  EXPECT_LT(OffDiagonalRatio(d->decoupled), 1e-2);
  // Decouple() applies the same transformation at every point.
  auto decoupled = Decouple(plant, d->t_y, d->t_u);
  ASSERT_TRUE(decoupled.ok());
  EXPECT_LT((decoupled->at(d->index) - d->decoupled).cwiseAbs().maxCoeff(), 1e-15 * p0.norm() * 10);

  EXPECT_EQ(StaticRealDecoupling(plant, 5000.0).status().field(), "f0_hz");
  EXPECT_EQ(Decouple(plant, Eigen::MatrixXd::Identity(3, 3), d->t_u).status().field(), "t_y");
}

TEST(MimoDecoupling, SvdDirectionsReconstructThePlant) {
  Eigen::ArrayXd f(3);
  f << 1.0, 50.0, 150.0;
  frf::Frf plant(f, 2, 2);
  for (int k = 0; k < 3; ++k) plant.set(k, MotionPlant(f[k]));
  auto svd = SingularValueDirections(plant);
  ASSERT_TRUE(svd.ok());
  for (int k = 0; k < 3; ++k) {
    const Eigen::MatrixXcd p = plant.at(k);
    const Eigen::MatrixXcd rebuilt =
        svd->u[k] * svd->singular_values.row(k).matrix().transpose().cast<C>().asDiagonal() *
        svd->v[k].adjoint();
    EXPECT_LT((rebuilt - p).norm(), 1e-12 * p.norm());
    EXPECT_GE(svd->singular_values(k, 0), svd->singular_values(k, 1));
    // sigma^2 are the eigenvalues of P^H P.
    const Eigen::VectorXd ev =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd>(p.adjoint() * p).eigenvalues();
    EXPECT_NEAR(svd->singular_values(k, 0), std::sqrt(ev[1]), 1e-12 * std::sqrt(ev[1]));
  }
}

}  // namespace
}  // namespace servotune::mimo
