// The forward shift, the inverse (M 2.10) and the bounded response of stable inversion (2.13-2.17).
#include <gtest/gtest.h>

#include <cmath>

#include "servotune/sdk/lti/stable_inversion.h"

namespace servotune::lti {
namespace {

StateSpace Discrete(Eigen::MatrixXd a, Eigen::MatrixXd b, Eigen::MatrixXd c, Eigen::MatrixXd d) {
  return {std::move(a), std::move(b), std::move(c), std::move(d), 0.01};
}

TEST(Inverse, UndoesTheSystemSampleBySample) {
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2), d(1, 1);
  a << 0.9, 0.2, -0.1, 0.7;
  b << 1.0, 0.5;
  c << 0.3, -1.2;
  d << 0.8;
  const StateSpace g = Discrete(a, b, c, d);
  auto inverse = Inverse(g);
  ASSERT_TRUE(inverse.ok()) << inverse.status().ToString();
  // u -> g -> y -> g^-1 -> u, both from rest.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2), xi = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 30; ++k) {
    const double u = std::sin(0.7 * k) + 0.1 * k;
    const double y = (g.C * x + g.D * u)(0);
    const double back = (inverse->C * xi + inverse->D * y)(0);
    EXPECT_NEAR(back, u, 1e-12 * (1 + std::abs(u)));
    x = g.A * x + g.B * u;
    xi = inverse->A * xi + inverse->B * y;
  }
}

TEST(Inverse, RefusesASingularFeedthrough) {
  const StateSpace g = Discrete(Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Ones(1, 1),
                                Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  auto inverse = Inverse(g);
  ASSERT_FALSE(inverse.ok());
  EXPECT_EQ(inverse.status().field(), "model.D");
}

TEST(ForwardShifted, IsTheOneSampleAheadOutput) {
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 1.0, 0.01, 0.0, 1.0;
  b << 5e-5, 0.01;
  c << 1.0, 0.0;
  auto shifted = ForwardShifted(Discrete(a, b, c, Eigen::MatrixXd::Zero(1, 1)));
  ASSERT_TRUE(shifted.ok());
  EXPECT_NEAR((shifted->C - c * a).norm(), 0.0, 1e-15);
  EXPECT_NEAR(shifted->D(0, 0), 5e-5, 1e-18);  // C B
}

// x[k+1] = a x[k] + w[k], y = x with |a| > 1: the bounded solution is x[k] = -sum_{j >= k}
// a^(k-j-1) w[j], the input held at its last value after the end.
TEST(SolveBounded, RunsAnUnstablePoleBackwardInTime) {
  const double a = -1.6;
  const StateSpace g = Discrete(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Ones(1, 1),
                                Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const int n = 40;
  Eigen::MatrixXd w(1, n);
  for (int k = 0; k < n; ++k) w(0, k) = std::exp(-0.5 * (k - 20) * (k - 20) / 9.0) + 0.25;
  auto bounded = SolveBounded(g, w);
  ASSERT_TRUE(bounded.ok()) << bounded.status().ToString();
  EXPECT_EQ(bounded->unstable_states, 1);
  for (int k = 0; k < n; ++k) {
    double expected = 0.0;
    for (int j = k; j < k + 400; ++j) expected -= std::pow(a, k - j - 1) * w(0, std::min(j, n - 1));
    EXPECT_NEAR(bounded->output(0, k), expected, 1e-12) << k;
  }
  // It satisfies the recursion everywhere.
  for (int k = 0; k + 1 < n; ++k)
    EXPECT_NEAR(bounded->state(0, k + 1), a * bounded->state(0, k) + w(0, k), 1e-12);
}

TEST(SolveBounded, IsTheCausalResponseFromRestForStablePoles) {
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2), d(1, 1);
  a << 0.5, 0.3, -0.3, 0.5;
  b << 1.0, -0.5;
  c << 1.0, 2.0;
  d << 0.1;
  const StateSpace g = Discrete(a, b, c, d);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(1, 25);
  for (int k = 3; k < 25; ++k) w(0, k) = std::cos(0.4 * k);
  auto bounded = SolveBounded(g, w);
  ASSERT_TRUE(bounded.ok());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  for (int k = 0; k < 25; ++k) {
    EXPECT_NEAR(bounded->output(0, k), (c * x + d * w.col(k))(0), 1e-13);
    x = a * x + b * w.col(k);
  }
}

}  // namespace
}  // namespace servotune::lti
