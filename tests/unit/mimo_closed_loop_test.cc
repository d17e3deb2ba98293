// Closed-loop FRFs: identities that hold at every grid point, checked against direct formulas.
#include <gtest/gtest.h>

#include <complex>
#include <random>

#include "servotune/sdk/mimo/closed_loop.h"

namespace servotune::mimo {
namespace {

using C = std::complex<double>;

frf::Frf Random(const Eigen::ArrayXd& f, int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  frf::Frf r(f, rows, cols);
  for (int k = 0; k < r.points(); ++k)
    for (int c = 0; c < rows * cols; ++c) r.values(k, c) = C(g(rng), g(rng));
  return r;
}

TEST(MimoClosedLoop, SensitivityIdentities) {
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(5, 1.0, 5.0);
  const frf::Frf p = Random(f, 3, 2, 1);
  frf::Frf c(f, 2, 3);
  c.values = Random(f, 2, 3, 2).values;
  auto cl = CloseLoop(p, c);
  ASSERT_TRUE(cl.ok()) << cl.status().ToString();
  const Eigen::MatrixXcd i3 = Eigen::MatrixXcd::Identity(3, 3);
  for (int k = 0; k < 5; ++k) {
    const Eigen::MatrixXcd l = p.at(k) * c.at(k);
    EXPECT_LT((cl->loop.at(k) - l).norm(), 1e-13);
    EXPECT_LT((cl->sensitivity.at(k) * (i3 + l) - i3).norm(), 1e-12);
    EXPECT_LT((cl->complementary.at(k) - l * (i3 + l).inverse()).norm(), 1e-12);
    EXPECT_LT((cl->process_sensitivity.at(k) - (i3 + l).inverse() * p.at(k)).norm(), 1e-12);
    EXPECT_LT((cl->control_sensitivity.at(k) - c.at(k) * (i3 + l).inverse()).norm(), 1e-12);
  }
  auto s = Sensitivity(cl->loop);
  auto t = ComplementarySensitivity(cl->loop);
  ASSERT_TRUE(s.ok() && t.ok());
  EXPECT_LT((s->values - cl->sensitivity.values).abs().maxCoeff(), 1e-15);
  EXPECT_LT((t->values - cl->complementary.values).abs().maxCoeff(), 1e-15);
}

TEST(MimoClosedLoop, SisoIsOneOverOnePlusL) {
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(4, 1.0, 4.0);
  frf::Frf l(f, 1, 1);
  l.values.col(0) << C(1.0, 2.0), C(-0.5, 0.1), C(3.0, -1.0), C(0.0, -0.2);
  auto s = Sensitivity(l);
  ASSERT_TRUE(s.ok());
  for (int k = 0; k < 4; ++k)
    EXPECT_LT(std::abs(s->values(k, 0) - 1.0 / (1.0 + l.values(k, 0))), 1e-15);
}

TEST(MimoClosedLoop, RejectsMismatchAndSingularReturnDifference) {
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(4, 1.0, 4.0);
  const frf::Frf p = Random(f, 2, 2, 3);
  EXPECT_EQ(CloseLoop(p, Random(f, 3, 2, 4)).status().field(), "controller");
  frf::Frf shifted = Random(f, 2, 2, 5);
  shifted.freq_hz[3] = 4.5;
  EXPECT_EQ(CloseLoop(p, shifted).status().field(), "controller.freq_hz[3]");
  frf::Frf l(f, 1, 1);
  l.values.setConstant(0.5);
  l.values(2, 0) = -1.0;  // 1 + L = 0: a closed-loop pole on the grid
  auto s = Sensitivity(l);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().field(), "loop.values[2]");
}

}  // namespace
}  // namespace servotune::mimo
