// The normal form and the desired state trajectory (M 2.3): y = C x^ = r exactly, x^ consistent
// with the dynamics (x^' - A x^ in range B), bounded with non-minimum-phase zeros (M 2.32-2.37),
// and the ccf formula of the thesis (2.29) for a model with zeros.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "servotune/sdk/lti/desired_state.h"

namespace servotune::lti {
namespace {

using Complex = std::complex<double>;

// G(s) = (s - z) / (s^2 (s + p)) in controllable canonical form: relative degree 2, zero at z.
StateSpace WithZero(double z, double p) {
  StateSpace g;
  g.A = Eigen::MatrixXd::Zero(3, 3);
  g.A(0, 1) = 1.0;
  g.A(1, 2) = 1.0;
  g.A(2, 2) = -p;
  g.B = Eigen::MatrixXd::Zero(3, 1);
  g.B(2, 0) = 1.0;
  g.C = Eigen::MatrixXd::Zero(1, 3);
  g.C(0, 0) = -z;
  g.C(0, 1) = 1.0;
  g.D = Eigen::MatrixXd::Zero(1, 1);
  return g;
}

std::vector<PiecewisePolynomial> Move(double start, double duration, double distance) {
  PiecewisePolynomial r;
  r.Add(RestToRestMove(start, duration, distance));
  return {r};
}

TEST(NormalForm, RelativeDegreeAndZeros) {
  auto form = ComputeNormalForm(WithZero(-3.0, 5.0));
  ASSERT_TRUE(form.ok()) << form.status().ToString();
  EXPECT_EQ(form->relative_degrees, std::vector<int>{2});
  ASSERT_EQ(form->Zeros().size(), 1);
  EXPECT_NEAR(form->Zeros()[0].real(), -3.0, 1e-12);
  EXPECT_NEAR(form->decoupling(0, 0), 1.0, 1e-15);  // c A b
}

TEST(NormalForm, RefusesAModelWithoutVectorRelativeDegree) {
  // Two outputs that see the inputs only through their sum: the decoupling matrix is singular.
  StateSpace g;
  g.A = Eigen::MatrixXd::Zero(2, 2);
  g.B = (Eigen::MatrixXd(2, 2) << 1, 1, 1, 1).finished();
  g.C = Eigen::MatrixXd::Identity(2, 2);
  g.D = Eigen::MatrixXd::Zero(2, 2);
  auto form = ComputeNormalForm(g);
  ASSERT_FALSE(form.ok());
  EXPECT_EQ(form.status().field(), "model.B");  // rank 1 < 2 inputs
}

// y = r at every time, and x^' - A x^ = B u for some u: N (x^' - A x^) = 0 for the rows N that
// annihilate B (central differences).
void ExpectConsistent(const StateSpace& g, const DesiredState& d,
                      const std::vector<PiecewisePolynomial>& r, double t0, double t1) {
  const double h = 1e-6;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(g.B, Eigen::ComputeFullU);
  const Eigen::MatrixXd null_b = svd.matrixU().rightCols(g.states() - g.inputs()).transpose();
  for (int i = 0; i <= 40; ++i) {
    const double t = t0 + (t1 - t0) * i / 40.0;
    const Eigen::MatrixXd x = d.At({t - h, t, t + h});
    for (int o = 0; o < g.outputs(); ++o)
      EXPECT_NEAR((g.C * x.col(1))(o), r[o].Value(t, 0), 1e-12 * (1 + std::abs(r[o].Value(t, 0))))
          << t;
    const Eigen::VectorXd rate = (x.col(2) - x.col(0)) / (2 * h);
    const Eigen::VectorXd residual = null_b * (rate - g.A * x.col(1));
    EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-6 * (1 + rate.cwiseAbs().maxCoeff())) << t;
  }
}

TEST(DesiredState, MinimumPhaseZeroFollowsTheReferenceFromRest) {
  const StateSpace g = WithZero(-3.0, 5.0);
  const auto r = Move(0.2, 0.5, 1.0);
  auto d = DesiredState::Create(g, r);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ExpectConsistent(g, *d, r, 0.05, 1.5);
  // At rest before the move, and at the final rest at the end: x = [r / (-z), 0, 0].
  EXPECT_LT(d->At({0.1}).cwiseAbs().maxCoeff(), 1e-15);
  const Eigen::VectorXd end = d->At({20.0}).col(0);
  EXPECT_NEAR(end[0], 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(end.tail(2).norm(), 0.0, 1e-9);
}

// (2.29)-(2.41) for this ccf model: x^_0 solves (D - z) x0 = r, x^ = [x0, x0', x0'']; with the
// unstable zero z = 2 the bounded solution is x0(t) = -int_t^inf e^(-z (s - t)) r(s) ds (2.36).
TEST(DesiredState, NonMinimumPhaseZeroAnticipatesTheMove) {
  const double z = 2.0;
  const StateSpace g = WithZero(z, 5.0);
  const auto r = Move(1.0, 0.5, 1.0);
  auto d = DesiredState::Create(g, r);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ExpectConsistent(g, *d, r, 0.0, 2.5);
  for (double t : {0.0, 0.5, 0.9, 1.2, 1.7, 3.0}) {
    // int_t^inf e^(-z (s - t)) r(s) ds by the composite Simpson rule over 40 s.
    const int n = 400000;
    const double h = 40.0 / n;
    double integral = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double s = t + i * h;
      const double wgt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      integral += wgt * std::exp(-z * (s - t)) * r[0].Value(s, 0);
    }
    integral *= h / 3.0;
    EXPECT_NEAR(d->At({t})(0, 0), -integral, 1e-9) << t;
  }
  // Before the move the state is not at rest: x0(0) = -e^(-2) int ... != 0.
  EXPECT_GT(std::abs(d->At({0.0})(0, 0)), 1e-3);
}

TEST(DesiredState, PhasorIsTheSteadyStateOfASine) {
  const StateSpace g = WithZero(-3.0, 5.0);
  auto d = DesiredState::Create(g, Move(0.0, 1.0, 1.0));
  ASSERT_TRUE(d.ok());
  const double w = 7.0;
  const Eigen::VectorXcd x = d->Phasor(Eigen::VectorXcd::Ones(1), w);
  // C X = R and (j w I - A) X = B U for some U.
  EXPECT_NEAR(std::abs((g.C.cast<Complex>() * x)(0) - 1.0), 0.0, 1e-13);
  const Eigen::VectorXcd residual = Complex(0, w) * x - g.A.cast<Complex>() * x;
  EXPECT_LT(std::abs(residual(0)) + std::abs(residual(1)), 1e-12);
}

}  // namespace
}  // namespace servotune::lti
