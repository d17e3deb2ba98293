// Polynomial reference trajectories: the degree-7 rest-to-rest move and piecewise sums.
#include <gtest/gtest.h>

#include <cmath>

#include "servotune/sdk/lti/trajectory.h"

namespace servotune::lti {
namespace {

TEST(RestToRestMove, StartsAndEndsAtRestWithBoundedSnap) {
  PiecewisePolynomial r;
  r.Add(RestToRestMove(0.1, 0.2, 3.0));
  EXPECT_EQ(r.degree(), 7);
  for (int k = 0; k <= 3; ++k) {
    EXPECT_DOUBLE_EQ(r.Value(0.1, k), 0.0) << k;
    EXPECT_NEAR(r.Value(0.3 - 1e-12, k), k == 0 ? 3.0 : 0.0, 1e-8 * 3.0 / std::pow(0.2, k) + 1e-5)
        << k;
    EXPECT_NEAR(r.Jump(0.1, k), 0.0, 1e-12) << k;
    EXPECT_NEAR(r.Jump(0.3, k), 0.0, 1e-6 * std::pow(5.0, k)) << k;
  }
  EXPECT_NEAR(r.Value(0.5, 0), 3.0, 1e-13);
  EXPECT_DOUBLE_EQ(r.Value(0.05, 0), 0.0);
  // Half way: p(1/2) = 1/2; the snap jumps at the start to 840 D / T^4 (p''''(0) = 24 * 35).
  EXPECT_NEAR(r.Value(0.2, 0), 1.5, 1e-12);
  EXPECT_NEAR(r.Jump(0.1, 4), 24 * 35 * 3.0 / std::pow(0.2, 4), 1e-6);
}

TEST(PiecewisePolynomial, DerivativesAgreeWithFiniteDifferences) {
  PiecewisePolynomial r;
  r.Add(RestToRestMove(0.0, 1.0, 2.0));
  r.Add({0.3, 0.8, (Eigen::VectorXd(4) << 0.0, 0.0, 1.5, -2.0).finished()});
  const double h = 1e-5;
  for (double t : {0.1, 0.45, 0.7, 0.95}) {
    for (int k = 0; k < 4; ++k) {
      const double fd = (r.Value(t + h, k) - r.Value(t - h, k)) / (2 * h);
      EXPECT_NEAR(r.Value(t, k + 1), fd, 1e-6 * (1 + std::abs(fd))) << t << " " << k;
    }
  }
  // The segment is held at its end value q(0.5) = 1.5 * 0.25 - 2 * 0.125 after 0.8 s.
  EXPECT_NEAR(r.Value(1.5, 0), 2.0 + 0.125, 1e-12);
  EXPECT_EQ(r.Breakpoints(), (std::vector<double>{0.0, 0.3, 0.8, 1.0}));
}

}  // namespace
}  // namespace servotune::lti
