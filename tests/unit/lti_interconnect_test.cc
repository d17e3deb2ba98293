// State-space connections, balancing, the state-space Tustin map and the cascade of a discrete
// SISO model, each held against per-frequency matrix algebra on the FRFs of its parts.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "pseudorandom_matrix.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/lti/tustin.h"

namespace servotune::lti {
namespace {

Eigen::MatrixXd Pseudorandom(int rows, int cols, unsigned seed) {
  return testing::PseudorandomMatrix(rows, cols, seed);
}

// A stable continuous model with n states, p outputs, m inputs.
StateSpace Model(int n, int p, int m, unsigned seed) {
  StateSpace s;
  s.A = Pseudorandom(n, n, seed) * 5.0;
  s.A.diagonal().array() -= 12.0;
  s.B = Pseudorandom(n, m, seed + 1);
  s.C = Pseudorandom(p, n, seed + 2);
  s.D = Pseudorandom(p, m, seed + 3) * 0.3;
  return s;
}

const Eigen::ArrayXd kGrid = (Eigen::ArrayXd::LinSpaced(40, -1.0, 2.5) * std::log(10.0)).exp();

frf::Frf Response(const StateSpace& s, const Eigen::ArrayXd& grid = kGrid) {
  StatusOr<frf::Frf> r = FrequencyResponse(s, grid);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return *r;
}

double MaxRelativeDifference(const frf::Frf& a, const frf::Frf& b) {
  double worst = 0.0;
  for (int k = 0; k < a.points(); ++k)
    worst = std::max(worst, (a.at(k) - b.at(k)).norm() / b.at(k).norm());
  return worst;
}

TEST(Interconnect, SeriesIsTheProductOfTheResponses) {
  const StateSpace f = Model(4, 3, 2, 10), g = Model(5, 2, 3, 20);
  StatusOr<StateSpace> s = Series(f, g);  // g * f
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->states(), 9);
  EXPECT_LT(MaxRelativeDifference(Response(*s), *frf::Multiply(Response(g), Response(f))), 1e-12);
}

TEST(Interconnect, SeriesWithAStaticGainTakesTheModelsSampleTime) {
  StateSpace f = Model(3, 2, 2, 30);
  f.sample_time_s = 1e-3;
  StatusOr<StateSpace> s = Series(StaticGain(Eigen::MatrixXd::Identity(2, 2) * 3.0), f);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->sample_time_s, 1e-3);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(10, 1.0, 400.0);
  const frf::Frf r = Response(*s, grid), rf = Response(f, grid);
  for (int k = 0; k < r.points(); ++k) EXPECT_LT((r.at(k) - 3.0 * rf.at(k)).norm(), 1e-12);
  StateSpace continuous = f;
  continuous.sample_time_s = 0.0;
  EXPECT_FALSE(Series(continuous, f).ok());  // two models with states, two sample times
}

TEST(Interconnect, ParallelIsTheSum) {
  const StateSpace a = Model(4, 2, 3, 40), b = Model(2, 2, 3, 50);
  StatusOr<StateSpace> s = Parallel(a, b);
  ASSERT_TRUE(s.ok());
  EXPECT_LT(MaxRelativeDifference(Response(*s), *frf::Add(Response(a), Response(b))), 1e-12);
}

TEST(Interconnect, FeedbackIsTheClosedLoopOfTheResponses) {
  const StateSpace f = Model(5, 2, 2, 60), h = Model(3, 2, 2, 70);
  for (const int sign : {-1, 1}) {
    StatusOr<StateSpace> s = Feedback(f, h, sign);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    const frf::Frf ff = Response(f), hh = Response(h), cl = Response(*s);
    for (int k = 0; k < ff.points(); ++k) {
      // y = F (u + sign H y)  =>  y = (I - sign F H)^-1 F u.
      const Eigen::MatrixXcd expected =
          (Eigen::MatrixXcd::Identity(2, 2) - double(sign) * ff.at(k) * hh.at(k))
              .partialPivLu()
              .solve(ff.at(k));
      EXPECT_LT((cl.at(k) - expected).norm() / expected.norm(), 1e-12) << k;
    }
  }
}

TEST(Interconnect, AppendIsBlockDiagonal) {
  const StateSpace a = Model(2, 1, 2, 80), b = Model(3, 2, 1, 90);
  StatusOr<StateSpace> s = Append({a, b});
  ASSERT_TRUE(s.ok());
  const frf::Frf r = Response(*s), ra = Response(a), rb = Response(b);
  ASSERT_EQ(r.outputs, 3);
  ASSERT_EQ(r.inputs, 3);
  for (int k = 0; k < r.points(); ++k) {
    EXPECT_LT((r.at(k).topLeftCorner(1, 2) - ra.at(k)).norm(), 1e-14);
    EXPECT_LT((r.at(k).bottomRightCorner(2, 1) - rb.at(k)).norm(), 1e-14);
    EXPECT_EQ(r.at(k).topRightCorner(1, 1).norm(), 0.0);
  }
}

TEST(Interconnect, BalancingKeepsTheResponseAndEvensTheScales) {
  StateSpace s = Model(6, 2, 2, 100);
  Eigen::VectorXd t(6);
  t << 1e-4, 1.0, 1e3, 1e-2, 1e5, 10.0;  // a badly scaled realisation of the same system
  s.A = t.cwiseInverse().asDiagonal() * s.A * t.asDiagonal();
  s.B = t.cwiseInverse().asDiagonal() * s.B;
  s.C = s.C * t.asDiagonal();
  const BalancedRealisation b = BalanceStates(s);
  EXPECT_LT(MaxRelativeDifference(Response(b.model), Response(s)), 1e-13);
  // The scaling is exact: A = S A_b S^-1.
  EXPECT_EQ((b.scaling.asDiagonal() * b.model.A * b.scaling.cwiseInverse().asDiagonal() - s.A)
                .cwiseAbs()
                .maxCoeff(),
            0.0);
  const auto spread = [](const Eigen::MatrixXd& a) {
    return a.cwiseAbs().maxCoeff() / a.cwiseAbs().colwise().sum().minCoeff();
  };
  EXPECT_LT(spread(b.model.A), 1e-3 * spread(s.A));
}

TEST(StateSpaceTustin, ResponseIsTheContinuousOneAtTheWarpedFrequency) {
  const StateSpace s = Model(6, 2, 3, 110);
  const double ts = 1e-3, prewarp = 50.0;
  StatusOr<StateSpace> d = Tustin(s, ts, prewarp);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(30, 1.0, 450.0);
  const double c = *TustinConstant(ts, prewarp);
  const frf::Frf discrete = Response(*d, grid);
  const frf::Frf warped = Response(s, TustinEquivalentFrequencyHz(grid, ts, c));
  for (int k = 0; k < grid.size(); ++k)
    EXPECT_LT((discrete.at(k) - warped.at(k)).norm() / warped.at(k).norm(), 1e-12) << k;
}

TEST(StateSpaceTustin, AgreesWithTheTransferFunctionMap) {
  // H(s) = (s + 3) / (s^2 + 2 s + 100) as a companion realisation.
  StateSpace s;
  s.A.resize(2, 2);
  s.A << 0.0, 1.0, -100.0, -2.0;
  s.B.resize(2, 1);
  s.B << 0.0, 1.0;
  s.C.resize(1, 2);
  s.C << 3.0, 1.0;
  s.D = Eigen::MatrixXd::Zero(1, 1);
  ContinuousTf tf;
  tf.num = Eigen::Vector2d(1.0, 3.0);
  tf.den = Eigen::Vector3d(1.0, 2.0, 100.0);
  StatusOr<StateSpace> d = Tustin(s, 0.01, 0.0);
  StatusOr<DiscreteTf> t = TustinTf(tf, 0.01, 0.0);
  ASSERT_TRUE(d.ok() && t.ok());
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(20, 0.5, 49.0);
  const frf::Frf r = Response(*d, grid);
  const Eigen::ArrayXcd expected = t->Evaluate(grid);
  for (int k = 0; k < grid.size(); ++k)
    EXPECT_LT(std::abs(r.at(k)(0, 0) - expected[k]) / std::abs(expected[k]), 1e-12);
}

TEST(StateSpaceCascade, BiquadsReproduceTheDiscreteModel) {
  for (const int n : {1, 4, 7}) {
    StatusOr<StateSpace> d = Tustin(Model(n, 1, 1, 120 + n), 2e-4, 0.0);
    ASSERT_TRUE(d.ok());
    StatusOr<BiquadCascade> cascade = ToBiquadCascade(*d);
    ASSERT_TRUE(cascade.ok()) << cascade.status().ToString();
    EXPECT_EQ(static_cast<int>(cascade->sections.size()), (n + 1) / 2);
    EXPECT_TRUE(cascade->Stable());
    const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(50, 1.0, 2400.0);
    const frf::Frf r = Response(*d, grid);
    const Eigen::ArrayXcd h = cascade->Evaluate(grid);
    for (int k = 0; k < grid.size(); ++k)
      EXPECT_LT(std::abs(h[k] - r.at(k)(0, 0)) / std::abs(r.at(k)(0, 0)), 1e-10) << n << " " << k;
  }
}

TEST(StateSpaceCascade, RefusesAStrictlyProperModel) {
  StateSpace d = Model(2, 1, 1, 130);
  d.D.setZero();
  d.sample_time_s = 1e-3;
  StatusOr<BiquadCascade> cascade = ToBiquadCascade(d);
  ASSERT_FALSE(cascade.ok());
  EXPECT_EQ(cascade.status().field(), "D");
}

}  // namespace
}  // namespace servotune::lti
