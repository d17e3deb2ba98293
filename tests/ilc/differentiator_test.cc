// The sampled-data differentiators of M (4.12) and (4.31) against analytic derivatives and against
// an independently computed exact sampled-data inverse of the n-th order integrator.
#include "differentiator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace servotune::ilc {
namespace {

// r(t) = sum_i a_i t^i and its derivatives on the grid t = k T_s: N x orders.
ReferenceSamples PolynomialSamples(const Eigen::VectorXd& a, int samples, int orders, double ts) {
  ReferenceSamples r = ReferenceSamples::Zero(samples, orders);
  for (int k = 0; k < samples; ++k) {
    const double t = k * ts;
    for (int m = 0; m < orders; ++m) {
      for (int i = m; i < a.size(); ++i) {
        double c = a[i];
        for (int d = 0; d < m; ++d) c *= i - d;
        r(k, m) += c * std::pow(t, i - m);
      }
    }
  }
  return r;
}

double Derivative(const Eigen::VectorXd& a, double t, int m) {
  double v = 0.0;
  for (int i = m; i < a.size(); ++i) {
    double c = a[i];
    for (int d = 0; d < m; ++d) c *= i - d;
    v += c * std::pow(t, i - m);
  }
  return v;
}

Eigen::VectorXd RandomCoefficients(int degree, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd a(degree + 1);
  for (int i = 0; i <= degree; ++i) a[i] = u(rng);
  return a;
}

// The continuous chain x' = A_nc x + b_nc u (M 4.17) integrated by classical Runge-Kutta over one
// sample with u held: exact here, since the solution is a polynomial of degree n <= 4 in t.
Eigen::VectorXd Rk4Sample(Eigen::VectorXd x, double u, double ts, int steps) {
  const int n = static_cast<int>(x.size());
  auto f = [&](const Eigen::VectorXd& s) {
    Eigen::VectorXd d(n);
    for (int i = 0; i + 1 < n; ++i) d[i] = s[i + 1];
    d[n - 1] = u;
    return d;
  };
  const double h = ts / steps;
  for (int s = 0; s < steps; ++s) {
    const Eigen::VectorXd k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                          k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

TEST(MultirateZohDifferentiator, EqualsTheExactDerivativeForPolynomialsOfDegreeAtMostN) {
  const double ts = 0.01;
  for (int n = 1; n <= 4; ++n) {
    // Degree < n: the free chain follows r exactly, so xi_mr^n r = 0; degree n: r^(n) is constant
    // and held exactly by the ZOH.
    for (int degree : {n - 1, n}) {
      const Eigen::VectorXd a = RandomCoefficients(degree, 10 * n + degree);
      const int samples = 8 * n + 1;  // the last block's end state is inside the trial
      auto psi = MultirateZohDifference(PolynomialSamples(a, samples, n, ts), n, ts);
      ASSERT_TRUE(psi.ok()) << psi.status().ToString();
      const double expected = degree == n ? Derivative(a, 0.0, n) : 0.0;
      for (int k = 0; k + n < samples; ++k) {
        EXPECT_NEAR((*psi)[k], expected, 1e-7 * (1 + std::abs(expected)))
            << "n " << n << " k " << k;
      }
    }
  }
}

TEST(MultirateZohDifferentiator, IsTheLiftedSampledDataInverseOfTheIntegratorChain) {
  // Independently: build the n-sample map x(n T_s) = Phi x(0) + Gamma u_ by integrating the
  // continuous chain (RK4), and solve Gamma u_ = x_end - Phi x_0 for every block of a degree-7
  // polynomial; xi_mr^n must give those inputs (M Thm 4.1).
  const double ts = 0.005;
  for (int n = 1; n <= 4; ++n) {
    Eigen::MatrixXd phi(n, n), gamma(n, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd x = Eigen::VectorXd::Unit(n, j);
      for (int s = 0; s < n; ++s) x = Rk4Sample(x, 0.0, ts, 4);
      phi.col(j) = x;
      x = Eigen::VectorXd::Zero(n);
      for (int s = 0; s < n; ++s) x = Rk4Sample(x, s == j ? 1.0 : 0.0, ts, 4);
      gamma.col(j) = x;
    }
    const Eigen::VectorXd a = RandomCoefficients(7, 7 + n) * 100.0;
    const int samples = 12 * n + 1;
    const ReferenceSamples r = PolynomialSamples(a, samples, n, ts);
    auto psi = MultirateZohDifference(r, n, ts);
    ASSERT_TRUE(psi.ok());
    for (int start = 0; start + n < samples; start += n) {
      const Eigen::VectorXd x0 = r.row(start).transpose(), x1 = r.row(start + n).transpose();
      const Eigen::VectorXd u = gamma.fullPivLu().solve(x1 - phi * x0);
      for (int s = 0; s < n; ++s) {
        EXPECT_NEAR((*psi)[start + s], u[s], 1e-7 * (1 + u.cwiseAbs().maxCoeff()))
            << "n " << n << " block " << start / n;
      }
      // State compatibility (M 5.7): the chain driven by the held inputs hits every state.
      Eigen::VectorXd x = x0;
      for (int s = 0; s < n; ++s) x = Rk4Sample(x, (*psi)[start + s], ts, 4);
      EXPECT_LT((x - x1).norm(), 1e-9 * (1 + x1.norm())) << "n " << n;
    }
  }
}

TEST(BackwardDifferentiator, CentredStencilIsExactForDegreeNPlusOne) {
  const double ts = 0.01;
  for (int n = 0; n <= 4; ++n) {
    const Eigen::VectorXd a = RandomCoefficients(n + 1, 3 + n);
    const int samples = 20;
    const Eigen::VectorXd psi = BackwardDifference(PolynomialSamples(a, samples, 1, ts), n, ts);
    // (4.12) with z^(n/2) is centred at k (odd n: with the half-sample average), so the error is
    // of order T_s^2 r^(n+2): zero for degree n + 1. Away from the ends (held values there).
    for (int k = 3; k < samples - 3; ++k) {
      const double exact = Derivative(a, k * ts, n);
      EXPECT_NEAR(psi[k], exact, 1e-6 * (1 + std::abs(exact))) << "n " << n << " k " << k;
    }
  }
}

TEST(BackwardDifferentiator, SecondOrderStencil) {
  // xi_bd^2 r[k] = (r[k+1] - 2 r[k] + r[k-1]) / T_s^2 (4.13), from the definition.
  ReferenceSamples r(5, 1);
  r << 0.0, 1.0, 4.0, 2.0, -1.0;
  const Eigen::VectorXd psi = BackwardDifference(r, 2, 0.5);
  EXPECT_DOUBLE_EQ(psi[1], (4.0 - 2.0 + 0.0) / 0.25);
  EXPECT_DOUBLE_EQ(psi[2], (2.0 - 8.0 + 1.0) / 0.25);
  EXPECT_DOUBLE_EQ(psi[0], (1.0 - 0.0 + 0.0) / 0.25);   // r[-1] = r[0] (at rest before)
  EXPECT_DOUBLE_EQ(psi[4], (-1.0 + 2.0 + 2.0) / 0.25);  // r[5] = r[4] (at rest after)
}

TEST(MultirateZohDifferentiator, NeedsTheDerivativesUpToOrderNMinusOne) {
  ReferenceSamples r = ReferenceSamples::Zero(10, 2);
  auto psi = MultirateZohDifference(r, 4, 0.01);
  ASSERT_FALSE(psi.ok());
  EXPECT_EQ(psi.status().field(), "reference.orders");
  EXPECT_NE(psi.status().message().find("r^(3)"), std::string::npos) << psi.status().message();
}

}  // namespace
}  // namespace servotune::ilc
