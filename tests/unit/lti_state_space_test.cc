// State space: the matrix exponential, ZOH discretisation, the integrator chains of M
// (4.17)/(4.24), lifting (4.23) and frequency responses.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/state_space.h"

namespace servotune::lti {
namespace {

using Complex = std::complex<double>;

double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

Eigen::Matrix4d TestMatrix() {
  Eigen::Matrix4d a;
  a << -1.5, 2.0, 0.3, 0.0,  //
      -3.0, -0.4, 1.1, 0.7,  //
      0.2, -2.5, -0.9, 4.0,  //
      1.0, 0.0, -3.3, -2.2;
  return a;
}

// Reference values: /usr/bin/python3 (Debian 12, scipy 1.10.1),
//   A = [[-1.5, 2, 0.3, 0], [-3, -0.4, 1.1, 0.7], [0.2, -2.5, -0.9, 4], [1, 0, -3.3, -2.2]]
//   scipy.linalg.expm(A * scale), printed with repr(float(x)).
// The scales put ||A scale||_1 (6.9 scale) in every branch of the algorithm: Pade 3, 5, 7, 9 and
// Pade 13 with 1 and 3 squarings.
struct ExpmReference {
  double scale;
  double e[4][4];
};

const ExpmReference kScipyExpm[] = {
    {0.002,
     {{0.9969926494335642, 0.003990887711921217, 0.0006029386485497027, 5.195977402095884e-06},
      {-0.005986736773083398, 0.999182857736604, 0.0021907043631300993, 0.0014051196942346446},
      {0.00042198039171727447, -0.004992622481135054, 0.998169930168751, 0.007971664732976358},
      {0.0019912395389200055, 2.04477300288076e-05, -0.006578902763110013, 0.9955833702063617}}},
    {0.03,
     {{0.9534384144383734, 0.05791377395373835, 0.009594647427951642, 0.001154465296697842},
      {-0.08694710751597902, 0.984263401073225, 0.030863797766957433, 0.022026306695646824},
      {0.01075429317677062, -0.07310480163490048, 0.9665204437479248, 0.11352497460147094},
      {0.027908860168018173, 0.004432706014648465, -0.09414521127460253, 0.9305402051362834}}},
    {0.05,
     {{0.9208437449978293, 0.09414216737893272, 0.016522273626096155, 0.0031718940912232266},
      {-0.1413976255963874, 0.9698636979681191, 0.048991685990724364, 0.03760634861788344},
      {0.022816992908063674, -0.1192973529633135, 0.9375741643644904, 0.18185196190004788},
      {0.04397646123187849, 0.011970177466939014, -0.15132967610144807, 0.8809406131600109}}},
    {0.25,
     {{0.5632212084932882, 0.3467552842635904, 0.08473594539474624, 0.06544401640609648},
      {-0.5192786762920166, 0.7088376895330823, 0.12054561746795664, 0.18669923573656588},
      {0.26894235092769225, -0.4054733762550149, 0.4806075113291739, 0.5415439920203308},
      {0.07046982001647371, 0.2090931005962325, -0.46700408191958914, 0.34706269459298755}}},
    {1.0,
     {{-0.20762865687559215, 0.24705468335858305, -0.043736448175244996, 0.14782077278679134},
      {-0.32579292359360296, -0.06495286320599693, -0.1392533868628668, -0.04880174016038435},
      {0.16498426754399637, 0.3191656159778775, -0.08690696914687063, -0.02626191659985529},
      {-0.46827182412453733, 0.12375641781434989, 0.03696390127406722, -0.060409989695368885}}},
    {4.0,
     {{0.005005539417397889, 0.02136727912012088, 0.0005459059704950855, 0.011633437602094213},
      {-0.029550886417197823, 0.014694044404099311, -0.00711185063820154, 0.003596138975614682},
      {0.022475180900754035, 0.00920744044164138, 0.0038885654304718323, 0.006016783311232222},
      {-0.027297814348631034, 0.01807358090809333, -0.005218363490159369, 0.005210327911263069}}},
};

TEST(Expm, MatchesScipyInEveryBranch) {
  for (const ExpmReference& ref : kScipyExpm) {
    Eigen::Matrix4d expected;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) expected(i, j) = ref.e[i][j];
    EXPECT_LT(RelativeError(Expm(TestMatrix() * ref.scale), expected), 1e-12)
        << "scale " << ref.scale;
  }
}

TEST(Expm, RotationGeneratorNeedsManySquarings) {
  // e^([[0, w], [-w, 0]]) = [[cos w, sin w], [-sin w, cos w]]; ||.||_1 = 40 forces 3 squarings.
  const double w = 40.0;
  Eigen::Matrix2d m;
  m << 0.0, w, -w, 0.0;
  Eigen::Matrix2d expected;
  expected << std::cos(w), std::sin(w), -std::sin(w), std::cos(w);
  EXPECT_LT((Expm(m) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Expm, DiagonalIsElementwiseExp) {
  const Eigen::Vector3d d(-7.0, 0.5, 3.0);
  const Eigen::MatrixXd e = Expm(d.asDiagonal().toDenseMatrix());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(e(i, i) / std::exp(d[i]), 1.0, 1e-13);
  EXPECT_EQ(e(0, 1), 0.0);
}

TEST(Zoh, DoubleIntegratorEqualsClosedForm) {
  for (double t : {1e-4, 1e-3, 0.02, 1.0, 7.5}) {
    StatusOr<StateSpace> chain = IntegratorChain(2);
    ASSERT_TRUE(chain.ok());
    StatusOr<StateSpace> d = ZohDiscretize(*chain, t);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    Eigen::Matrix2d a;
    a << 1.0, t, 0.0, 1.0;
    const Eigen::Vector2d b(t * t / 2.0, t);
    EXPECT_LT(RelativeError(d->A, a), 1e-12) << "T = " << t;
    EXPECT_LT(RelativeError(d->B, b), 1e-12) << "T = " << t;
    EXPECT_EQ(d->sample_time_s, t);
  }
}

TEST(Zoh, ExpmOfIntegratorChainEqualsTaylorClosedForm) {
  // M (4.24): the block exponential against A_nd(i, j) = T^(j-i)/(j-i)!, b_nd(i) = T^(n-i)/(n-i)!.
  for (int n = 1; n <= 4; ++n) {
    for (double t : {1e-3, 0.1, 2.0, 9.0}) {
      StatusOr<StateSpace> d = ZohDiscretize(*IntegratorChain(n), t);
      StatusOr<StateSpace> closed = IntegratorChainZoh(n, t);
      ASSERT_TRUE(d.ok() && closed.ok());
      EXPECT_LT(RelativeError(d->A, closed->A), 1e-12) << "n = " << n << ", T = " << t;
      EXPECT_LT(RelativeError(d->B, closed->B), 1e-12) << "n = " << n << ", T = " << t;
    }
  }
  // A spot value of the closed form itself: n = 4, T = 2: b = [2^4/24, 2^3/6, 2^2/2, 2].
  StatusOr<StateSpace> closed = IntegratorChainZoh(4, 2.0);
  EXPECT_DOUBLE_EQ(closed->B(0, 0), 16.0 / 24.0);
  EXPECT_DOUBLE_EQ(closed->B(1, 0), 8.0 / 6.0);
  EXPECT_DOUBLE_EQ(closed->A(0, 3), 8.0 / 6.0);
  EXPECT_DOUBLE_EQ(closed->A(1, 3), 2.0);
}

TEST(Zoh, MassSpringDamperMatchesScipy) {
  // m = 2, k = 800, c = 3, T_s = 1 ms. Reference: /usr/bin/python3, scipy 1.10.1,
  // scipy.signal.cont2discrete((A, B, C, D), 1e-3, method='zoh').
  StateSpace c;
  c.A.resize(2, 2);
  c.A << 0.0, 1.0, -400.0, -1.5;
  c.B = Eigen::Vector2d(0.0, 0.5);
  c.C = Eigen::RowVector2d(1.0, 0.0);
  c.D = Eigen::MatrixXd::Zero(1, 1);
  StatusOr<StateSpace> d = ZohDiscretize(c, 1e-3);
  ASSERT_TRUE(d.ok());
  Eigen::Matrix2d a;
  a << 0.9998001066250906, 0.000999183759502579, -0.39967350380103167, 0.9983013309858367;
  EXPECT_LT(RelativeError(d->A, a), 1e-13);
  EXPECT_LT(RelativeError(d->B, Eigen::Vector2d(2.4986671863677216e-07, 0.0004995918797512896)),
            1e-13);
}

TEST(Lift, OneLiftedStepEqualsNSamples) {
  // A 2-state, 2-input, 1-output discrete model simulated sample by sample against (4.23).
  StateSpace d;
  d.A.resize(2, 2);
  d.A << 0.9, 0.2, -0.1, 0.7;
  d.B.resize(2, 2);
  d.B << 1.0, 0.0, 0.5, -1.0;
  d.C = Eigen::RowVector2d(1.0, -2.0);
  d.D = Eigen::RowVector2d(0.3, 0.1);
  d.sample_time_s = 0.01;
  const int n = 3;
  StatusOr<StateSpace> l = Lift(d, n);
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_DOUBLE_EQ(l->sample_time_s, 0.03);
  const Eigen::Vector2d x0(0.4, -1.3);
  Eigen::MatrixXd u(2, n);
  u << 1.0, -2.0, 0.5, 0.25, 3.0, -1.0;
  Eigen::Vector2d x = x0;
  Eigen::VectorXd y(n);
  for (int k = 0; k < n; ++k) {
    y[k] = (d.C * x + d.D * u.col(k))(0);
    x = d.A * x + d.B * u.col(k);
  }
  const Eigen::VectorXd u_lifted = Eigen::Map<const Eigen::VectorXd>(u.data(), 2 * n);
  EXPECT_LT((l->A * x0 + l->B * u_lifted - x).norm(), 1e-14);
  EXPECT_LT((l->C * x0 + l->D * u_lifted - y).norm(), 1e-14);
}

TEST(Lift, LiftedIntegratorChainInputMatrixIsInvertible) {
  // Theorem 4.1 needs the lifted B_nd invertible; for n = 2: [[T^2/2 + T^2, T^2/2], [T, T]].
  const double t = 0.01;
  StatusOr<StateSpace> l = Lift(*IntegratorChainZoh(2, t), 2);
  ASSERT_TRUE(l.ok());
  Eigen::Matrix2d b;
  b << 1.5 * t * t, 0.5 * t * t, t, t;
  EXPECT_LT(RelativeError(l->B, b), 1e-14);
  EXPECT_GT(std::abs(l->B.determinant()), 0.0);
}

TEST(FrequencyResponse, DiscreteDoubleIntegratorEqualsZohTransferFunction) {
  // ZOH of 1/s^2: H(z) = T^2 (z + 1) / (2 (z - 1)^2).
  const double t = 1e-3;
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(7, 1.0, 480.0);
  StatusOr<frf::Frf> h = FrequencyResponse(*IntegratorChainZoh(2, t), f);
  ASSERT_TRUE(h.ok());
  EXPECT_EQ(h->sample_time_s, t);
  for (int k = 0; k < f.size(); ++k) {
    const Complex z = std::polar(1.0, 2.0 * std::numbers::pi * f[k] * t);
    const Complex expected = t * t * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0));
    EXPECT_LT(std::abs(h->values(k, 0) - expected) / std::abs(expected), 1e-10) << f[k];
  }
}

TEST(FrequencyResponse, ContinuousMassSpringDamper) {
  StateSpace c;
  c.A.resize(2, 2);
  c.A << 0.0, 1.0, -400.0, -1.5;
  c.B = Eigen::Vector2d(0.0, 0.5);
  c.C = Eigen::RowVector2d(1.0, 0.0);
  c.D = Eigen::MatrixXd::Zero(1, 1);
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(5, 0.5, 50.0);
  StatusOr<frf::Frf> h = FrequencyResponse(c, f);
  ASSERT_TRUE(h.ok());
  for (int k = 0; k < f.size(); ++k) {
    const Complex s(0.0, 2.0 * std::numbers::pi * f[k]);
    const Complex expected = 1.0 / (2.0 * s * s + 3.0 * s + 800.0);
    EXPECT_LT(std::abs(h->values(k, 0) - expected) / std::abs(expected), 1e-13);
  }
}

TEST(StateSpaceValidation, BadInputsAreNamed) {
  StateSpace c = *IntegratorChain(2);
  for (double t : {0.0, -1e-3, std::nan("")}) {
    StatusOr<StateSpace> d = ZohDiscretize(c, t);
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(d.status().field(), "sample_time_s");
  }
  StateSpace nan_a = c;
  nan_a.A(0, 1) = std::nan("");
  StatusOr<StateSpace> d = ZohDiscretize(nan_a, 1e-3);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().field(), "model.A(0, 1)");
  EXPECT_NE(d.status().message().find("NaN"), std::string::npos);

  StateSpace wrong_b = c;
  wrong_b.B = Eigen::MatrixXd::Zero(3, 1);
  EXPECT_EQ(ZohDiscretize(wrong_b, 1e-3).status().field(), "model.B");

  EXPECT_EQ(IntegratorChain(0).status().field(), "n");
  EXPECT_EQ(IntegratorChainZoh(2, -1.0).status().field(), "sample_time_s");
  EXPECT_EQ(Lift(c, 2).status().field(), "model.sample_time_s");  // continuous model
  EXPECT_EQ(ZohDiscretize(*IntegratorChainZoh(2, 1e-3), 1e-3).status().field(),
            "model.sample_time_s");  // already discrete
  EXPECT_EQ(FrequencyResponse(c, Eigen::ArrayXd::Constant(2, -1.0)).status().field(), "freq_hz[0]");
}

}  // namespace
}  // namespace servotune::lti
