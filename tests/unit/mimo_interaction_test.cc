// RGA (M 1.9), interaction index (M 1.10 / 7.16) and Gershgorin bands (M 1.11) against closed
// forms.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>

#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/rga.h"

namespace servotune::mimo {
namespace {

using C = std::complex<double>;

Eigen::MatrixXcd RandomComplex(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXcd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = C(g(rng), g(rng));
  return m;
}

TEST(MimoRga, TwoByTwoMatchesClosedForm) {
  Eigen::MatrixXcd p(2, 2);
  p << C(2.0, 1.0), C(0.5, -0.3), C(-0.7, 0.2), C(1.5, -2.0);
  auto rga = RelativeGainArray(p);
  ASSERT_TRUE(rga.ok()) << rga.status().ToString();
  // lambda_11 = 1 / (1 - p12 p21 / (p11 p22)); the other entries follow from the unit sums.
  const C l11 = 1.0 / (1.0 - p(0, 1) * p(1, 0) / (p(0, 0) * p(1, 1)));
  EXPECT_LT(std::abs((*rga)(0, 0) - l11), 1e-14);
  EXPECT_LT(std::abs((*rga)(1, 1) - l11), 1e-14);
  EXPECT_LT(std::abs((*rga)(0, 1) - (1.0 - l11)), 1e-14);
  EXPECT_LT(std::abs((*rga)(1, 0) - (1.0 - l11)), 1e-14);
  EXPECT_NEAR(RgaNumber(*rga), 2.0 * std::abs(l11 - 1.0) + 2.0 * std::abs(1.0 - l11), 1e-14);
}

TEST(MimoRga, RowsAndColumnsSumToOneAndScalingDoesNotMatter) {
  const Eigen::MatrixXcd p = RandomComplex(5, 7);
  auto rga = RelativeGainArray(p);
  ASSERT_TRUE(rga.ok());
  for (int i = 0; i < 5; ++i) {
    EXPECT_LT(std::abs(rga->row(i).sum() - 1.0), 1e-12);
    EXPECT_LT(std::abs(rga->col(i).sum() - 1.0), 1e-12);
  }
  // Lambda(D1 P D2) = Lambda(P) for diagonal D1, D2.
  Eigen::VectorXcd d1(5), d2(5);
  d1 << 1.0, C(0.0, 3.0), -2.0, 0.1, C(1.0, 1.0);
  d2 << 7.0, 0.5, C(0.0, -1.0), 3.0, -0.2;
  auto scaled = RelativeGainArray(d1.asDiagonal() * p * d2.asDiagonal());
  ASSERT_TRUE(scaled.ok());
  EXPECT_LT((*scaled - *rga).cwiseAbs().maxCoeff(), 1e-12);
  // Diagonal: Lambda = I, RGA number 0.
  Eigen::MatrixXcd diag = Eigen::MatrixXcd::Zero(3, 3);
  diag.diagonal() << 2.0, C(0.0, 1.0), -4.0;
  EXPECT_LT(RgaNumber(*RelativeGainArray(diag)), 1e-15);
}

TEST(MimoRga, FrfPerFrequencyAndErrors) {
  Eigen::ArrayXd f(3);
  f << 1.0, 10.0, 100.0;
  frf::Frf p(f, 2, 2);
  for (int k = 0; k < 3; ++k) {
    Eigen::MatrixXcd m(2, 2);
    m << 1.0, 0.1 * (k + 1), C(0.0, 0.2), 2.0;
    p.set(k, m);
  }
  auto rga = RelativeGainArray(p);
  ASSERT_TRUE(rga.ok());
  for (int k = 0; k < 3; ++k)
    EXPECT_LT((rga->at(k) - *RelativeGainArray(p.at(k))).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(RgaNumber(*rga).size(), 3);
  p.set(1, Eigen::MatrixXcd::Ones(2, 2));  // singular
  auto bad = RelativeGainArray(p);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "plant.values[1]");
  EXPECT_NE(bad.status().message().find("10 Hz"), std::string::npos) << bad.status().message();
  EXPECT_EQ(RelativeGainArray(frf::Frf(f, 2, 3)).status().field(), "plant");
}

TEST(MimoInteraction, DiagonalPlantHasZeroIndex) {
  Eigen::MatrixXcd p = Eigen::MatrixXcd::Zero(4, 4);
  p.diagonal() << 1.0, C(0.0, 2.0), -3.0, C(1.0, -1.0);
  auto lambda = InteractionIndex(p);
  ASSERT_TRUE(lambda.ok());
  EXPECT_EQ(*lambda, 0.0);
}

TEST(MimoInteraction, TwoByTwoIsSqrtOfTheCouplingProduct) {
  Eigen::MatrixXcd p(2, 2);
  p << C(2.0, 1.0), C(0.5, -0.3), C(-0.7, 0.2), C(1.5, -2.0);
  auto m = InteractionMatrix(p);
  ASSERT_TRUE(m.ok());
  // (7.16), column normalisation: M_12 = |p12 / p22|, M_21 = |p21 / p11|.
  EXPECT_NEAR((*m)(0, 1), std::abs(p(0, 1) / p(1, 1)), 1e-15);
  EXPECT_NEAR((*m)(1, 0), std::abs(p(1, 0) / p(0, 0)), 1e-15);
  EXPECT_EQ((*m)(0, 0), 0.0);
  auto lambda = InteractionIndex(p);
  ASSERT_TRUE(lambda.ok());
  EXPECT_NEAR(*lambda, std::sqrt(std::abs(p(0, 1) * p(1, 0) / (p(0, 0) * p(1, 1)))), 1e-15);
}

TEST(MimoInteraction, FrfMatchesThePerMatrixIndex) {
  for (int n : {2, 3}) {
    const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(6, 1.0, 6.0);
    frf::Frf p(f, n, n);
    for (int k = 0; k < 6; ++k) p.set(k, RandomComplex(n, 100 + k));
    auto lambda = InteractionIndex(p);
    ASSERT_TRUE(lambda.ok());
    for (int k = 0; k < 6; ++k) EXPECT_NEAR((*lambda)[k], *InteractionIndex(p.at(k)), 1e-14);
  }
}

TEST(MimoInteraction, PerronRootIsTheSpectralRadiusAndRowsGiveTheSameIndex) {
  const Eigen::MatrixXcd p = RandomComplex(6, 3);
  auto m = InteractionMatrix(p);
  ASSERT_TRUE(m.ok());
  // Independent reference: power iteration on M + I (primitive: positive off-diagonal and unit
  // diagonal), whose Perron root is rho(M) + 1.
  Eigen::VectorXd x = Eigen::VectorXd::Ones(6);
  double rho = 0.0;
  for (int it = 0; it < 2000; ++it) {
    const Eigen::VectorXd y = (*m + Eigen::MatrixXd::Identity(6, 6)) * x;
    rho = y.norm() / x.norm();
    x = y / y.norm();
  }
  EXPECT_NEAR(PerronRoot(*m), rho - 1.0, 1e-10);
  // Row normalisation |P_lm / P_ll| is similar to M: the same Perron root.
  Eigen::MatrixXd rows(6, 6);
  for (int l = 0; l < 6; ++l)
    for (int c = 0; c < 6; ++c) rows(l, c) = l == c ? 0.0 : std::abs(p(l, c) / p(l, l));
  EXPECT_NEAR(PerronRoot(rows), PerronRoot(*m), 1e-10);
}

TEST(MimoInteraction, GershgorinRadii) {
  Eigen::ArrayXd f(2);
  f << 1.0, 2.0;
  frf::Frf p(f, 3, 3), c(f, 3, 3);
  for (int k = 0; k < 2; ++k) {
    p.set(k, RandomComplex(3, 11 + k) + 4.0 * Eigen::MatrixXcd::Identity(3, 3));
    Eigen::MatrixXcd ck = Eigen::MatrixXcd::Zero(3, 3);
    ck.diagonal() << C(1.0, 0.5), 2.0, C(0.0, -0.3);
    c.set(k, ck);
  }
  auto r = GeneralizedGershgorinRadius(p, c);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  auto lambda = InteractionIndex(p);
  for (int k = 0; k < 2; ++k)
    for (int l = 0; l < 3; ++l)  // (1.11)
      EXPECT_NEAR((*r)(k, l), (*lambda)[k] * std::abs(p.at(k)(l, l) * c.at(k)(l, l)), 1e-14);

  frf::Frf loop(f, 3, 3);
  for (int k = 0; k < 2; ++k) loop.set(k, p.at(k) * c.at(k));
  auto rows = GershgorinRadius(loop, GershgorinSide::kRows);
  auto cols = GershgorinRadius(loop, GershgorinSide::kColumns);
  ASSERT_TRUE(rows.ok() && cols.ok());
  for (int k = 0; k < 2; ++k) {
    const Eigen::MatrixXcd lk = loop.at(k);
    EXPECT_NEAR((*rows)(k, 0), std::abs(lk(0, 1)) + std::abs(lk(0, 2)), 1e-14);
    EXPECT_NEAR((*cols)(k, 0), std::abs(lk(1, 0)) + std::abs(lk(2, 0)), 1e-14);
    // Gershgorin's theorem: every eigenvalue lies in some row disc and in some column disc.
    const Eigen::VectorXcd eig = Eigen::ComplexEigenSolver<Eigen::MatrixXcd>(lk).eigenvalues();
    for (int e = 0; e < 3; ++e) {
      bool in_row = false, in_col = false;
      for (int i = 0; i < 3; ++i) {
        in_row |= std::abs(eig[e] - lk(i, i)) <= (*rows)(k, i) + 1e-12;
        in_col |= std::abs(eig[e] - lk(i, i)) <= (*cols)(k, i) + 1e-12;
      }
      EXPECT_TRUE(in_row && in_col);
    }
  }

  auto diagonal = DiagonalLoopGain(p, c);
  ASSERT_TRUE(diagonal.ok());
  auto clearance = GershgorinClearance(f, *diagonal, *r);
  ASSERT_TRUE(clearance.ok());
  double best = 1e300;
  for (int k = 0; k < 2; ++k)
    for (int l = 0; l < 3; ++l)
      best = std::min(best, std::abs(1.0 + (*diagonal)(k, l)) - (*r)(k, l));
  EXPECT_EQ(clearance->value, best);

  frf::Frf shifted = c;
  shifted.freq_hz[1] = 2.5;
  auto bad = GeneralizedGershgorinRadius(p, shifted);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "controller.freq_hz[1]");
  p.entry(2, 2).setZero();
  auto zero = InteractionIndex(p);
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.status().field(), "plant.values[0](2,2)");
}

}  // namespace
}  // namespace servotune::mimo
