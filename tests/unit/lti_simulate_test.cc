// The held-input response, exact between samples: the double integrator in closed form.
#include <gtest/gtest.h>

#include "servotune/sdk/lti/simulate.h"

namespace servotune::lti {
namespace {

TEST(SimulateHeld, DoubleIntegratorIsPiecewiseQuadratic) {
  StateSpace g;
  g.A = (Eigen::MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  g.B = (Eigen::MatrixXd(2, 1) << 0, 1).finished();
  g.C = (Eigen::MatrixXd(1, 2) << 1, 0).finished();
  g.D = Eigen::MatrixXd::Zero(1, 1);
  const double ts = 0.1;
  const Eigen::MatrixXd u = (Eigen::MatrixXd(1, 3) << 1.0, -2.0, 0.5).finished();
  auto r = SimulateHeld(g, Eigen::VectorXd::Zero(2), u, ts, 4);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_EQ(r->output.cols(), 12);
  double position = 0.0, velocity = 0.0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r->state(0, k), position, 1e-15);
    EXPECT_NEAR(r->state(1, k), velocity, 1e-15);
    for (int l = 0; l < 4; ++l) {
      const double tau = l * ts / 4;
      EXPECT_NEAR(r->output(0, k * 4 + l), position + velocity * tau + 0.5 * u(0, k) * tau * tau,
                  1e-15);
    }
    position += velocity * ts + 0.5 * u(0, k) * ts * ts;
    velocity += u(0, k) * ts;
  }
  EXPECT_NEAR(r->state(0, 3), position, 1e-15);
}

}  // namespace
}  // namespace servotune::lti
