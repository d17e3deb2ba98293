// Biquad cascades: evaluation, time-domain filtering (direct form II transposed), proto round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/polynomial.h"
#include "servotune/v1/common.pb.h"

namespace servotune::lti {
namespace {

constexpr double kPi = std::numbers::pi;

BiquadCascade TwoSections() {
  BiquadCascade c;
  c.gain = 1.7;
  c.sample_time_s = 1e-3;
  c.sections = {{0.2, 0.3, 0.1, -1.2, 0.5}, {1.0, -0.4, 0.25, 0.3, 0.2}};
  return c;
}

TEST(BiquadCascade, EvaluateMatchesScipySosfreqz) {
  // Reference: /usr/bin/python3, scipy 1.10.1:
  //   sos = [[0.2, 0.3, 0.1, 1, -1.2, 0.5], [1.0, -0.4, 0.25, 1, 0.3, 0.2]]
  //   1.7 * scipy.signal.sosfreqz(sos, worN=[1, 50, 137.5, 400, 499], fs=1000)[1]
  const Eigen::ArrayXd f = (Eigen::ArrayXd(5) << 1.0, 50.0, 137.5, 400.0, 499.0).finished();
  const Complex expected[] = {{1.9266761146748668, -0.013934643879338682},
                              {1.8569220380579814, -0.8512514460757333},
                              {0.053165158271925445, -1.0914463305917992},
                              {-0.03481953059013131, -0.0975540301886904},
                              {-4.012338176473074e-06, -0.0007253049601044797}};
  const Eigen::ArrayXcd h = TwoSections().Evaluate(f);
  for (int k = 0; k < 5; ++k)
    EXPECT_LT(std::abs(h[k] - expected[k]), 1e-14 * std::max(1.0, std::abs(expected[k]))) << f[k];
}

TEST(BiquadCascade, EvaluateEqualsTheExpandedDiscreteTransferFunction) {
  const BiquadCascade c = TwoSections();
  const DiscreteTf tf = c.ToDiscreteTf();
  EXPECT_EQ(tf.num.size(), 5);
  EXPECT_DOUBLE_EQ(tf.num[0], 1.7 * 0.2);
  EXPECT_DOUBLE_EQ(tf.den[4], 0.5 * 0.2);
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(101, 0.0, 500.0);
  EXPECT_LT((c.Evaluate(f) - tf.Evaluate(f)).abs().maxCoeff(), 1e-13);
  // Series of the single-section TFs, an independent expansion.
  DiscreteTf s1{Eigen::Vector3d(1.7 * 0.2, 1.7 * 0.3, 1.7 * 0.1), Eigen::Vector3d(1.0, -1.2, 0.5),
                1e-3};
  DiscreteTf s2{Eigen::Vector3d(1.0, -0.4, 0.25), Eigen::Vector3d(1.0, 0.3, 0.2), 1e-3};
  StatusOr<DiscreteTf> series = Series(s1, s2);
  ASSERT_TRUE(series.ok());
  EXPECT_LT((c.Evaluate(f) - series->Evaluate(f)).abs().maxCoeff(), 1e-13);
  s2.sample_time_s = 2e-3;
  EXPECT_EQ(Series(s1, s2).status().field(), "sample_time_s");
}

TEST(BiquadCascade, ImpulseResponseFollowsTheDifferenceEquation) {
  // y[n] = sum b_i x[n-i] - sum a_i y[n-i] on the expanded TF, against the DF-II-T sections.
  const BiquadCascade c = TwoSections();
  const DiscreteTf tf = c.ToDiscreteTf();
  const int n = 60;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  x[0] = 1.0;
  x[7] = -0.5;
  const Eigen::VectorXd y = c.Filter(x);
  Eigen::VectorXd ref = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    double acc = 0.0;
    for (int i = 0; i < tf.num.size() && i <= k; ++i) acc += tf.num[i] * x[k - i];
    for (int i = 1; i < tf.den.size() && i <= k; ++i) acc -= tf.den[i] * ref[k - i];
    ref[k] = acc;
  }
  EXPECT_LT((y - ref).cwiseAbs().maxCoeff(), 1e-14);
  // Streaming with Step() gives the same samples; Reset() restarts from zero state.
  CascadeFilterState state(c);
  for (int k = 0; k < n; ++k) EXPECT_DOUBLE_EQ(state.Step(x[k]), y[k]);
  state.Reset();
  EXPECT_DOUBLE_EQ(state.Step(1.0), y[0]);
}

TEST(BiquadCascade, SinusoidReachesTheSteadyStateAmplitudeOfTheFrf) {
  // A notch at 120 Hz (T_s = 1/4000) driven at 90 Hz: after the transient (pole radius e^-0.075
  // per sample) the output is |H| sin(w n T + arg H).
  const double t = 1.0 / 4000.0, f = 90.0;
  StatusOr<BiquadCascade> notch = NotchFilter::AtFrequency(120.0, 0.02, 0.4).Discrete(t);
  ASSERT_TRUE(notch.ok());
  const int n = 4000;
  Eigen::VectorXd x(n);
  for (int k = 0; k < n; ++k) x[k] = std::sin(2.0 * kPi * f * k * t);
  const Eigen::VectorXd y = notch->Filter(x);
  const Complex h = notch->Evaluate(Eigen::ArrayXd::Constant(1, f))[0];
  double worst = 0.0, peak = 0.0;
  for (int k = n - 200; k < n; ++k) {
    worst = std::max(worst,
                     std::abs(y[k] - std::abs(h) * std::sin(2.0 * kPi * f * k * t + std::arg(h))));
    peak = std::max(peak, std::abs(y[k]));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(peak, std::abs(h), 1e-3);  // sampled peak of the sinusoid, 200 samples at 90 Hz
  EXPECT_LT(std::abs(h), 0.8);           // and the notch does attenuate there
}

TEST(BiquadCascade, FromADiscreteTransferFunction) {
  // A fifth-order TF with a one-sample delay (b0 = 0) and a shorter numerator: the cascade must
  // reproduce it on the whole unit circle.
  DiscreteTf tf;
  tf.sample_time_s = 1e-4;
  tf.num = (Eigen::VectorXd(4) << 0.0, 0.3, -0.21, 0.05).finished();
  tf.den =
      PolyMultiply(PolyMultiply(Eigen::Vector3d(1.0, -1.6, 0.81), Eigen::Vector3d(1.0, 0.1, 0.3)),
                   Eigen::Vector2d(1.0, -0.95));
  StatusOr<BiquadCascade> c = ToBiquadCascade(tf);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->sections.size(), 3u);
  EXPECT_TRUE(c->Stable());
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(400, 0.0, 5000.0);
  const Eigen::ArrayXcd a = c->Evaluate(f), b = tf.Evaluate(f);
  EXPECT_LT(((a - b).abs() / b.abs()).maxCoeff(), 1e-12);
  // An FIR filter (den = 1) and the round trip cascade -> TF -> cascade.
  DiscreteTf fir{Eigen::Vector3d(0.25, 0.5, 0.25), Eigen::VectorXd::Ones(1), 1e-3};
  StatusOr<BiquadCascade> cf = ToBiquadCascade(fir);
  ASSERT_TRUE(cf.ok());
  EXPECT_LT((cf->Evaluate(f / 10.0) - fir.Evaluate(f / 10.0)).abs().maxCoeff(), 1e-14);
  StatusOr<BiquadCascade> round = ToBiquadCascade(TwoSections().ToDiscreteTf());
  ASSERT_TRUE(round.ok());
  const Eigen::ArrayXd g = Eigen::ArrayXd::LinSpaced(50, 0.0, 500.0);
  EXPECT_LT((round->Evaluate(g) - TwoSections().Evaluate(g)).abs().maxCoeff(), 1e-12);
  DiscreteTf bad = tf;
  bad.den[0] = 0.0;
  EXPECT_EQ(ToBiquadCascade(bad).status().field(), "tf.den[0]");
}

TEST(BiquadCascade, Stability) {
  EXPECT_TRUE(TwoSections().Stable());
  BiquadCascade c = TwoSections();
  c.sections[1].a2 = 1.0;  // poles on the unit circle
  EXPECT_FALSE(c.Stable());
  c.sections[1] = {1.0, 0.0, 0.0, -2.1, 1.0 - 1e-9};  // |a1| > 1 + a2: a real pole outside
  EXPECT_FALSE(c.Stable());
}

TEST(BiquadCascade, ProtoRoundTripAndValidation) {
  v1::DiscreteFilter proto;
  ToProto(TwoSections(), &proto);
  EXPECT_EQ(proto.sections_size(), 2);
  EXPECT_DOUBLE_EQ(proto.gain(), 1.7);
  EXPECT_DOUBLE_EQ(proto.sections(1).a2(), 0.2);
  StatusOr<BiquadCascade> back = FromProto(proto);
  ASSERT_TRUE(back.ok());
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(11, 1.0, 499.0);
  EXPECT_EQ((back->Evaluate(f) - TwoSections().Evaluate(f)).abs().maxCoeff(), 0.0);

  v1::DiscreteFilter bad = proto;
  bad.mutable_sections(1)->set_a1(std::nan(""));
  EXPECT_EQ(FromProto(bad).status().field(), "sections[1].a1");
  bad = proto;
  bad.set_sample_time_s(0.0);
  EXPECT_EQ(FromProto(bad).status().field(), "sample_time_s");
  bad = proto;
  bad.set_gain(INFINITY);
  const Status s = FromProto(bad).status();
  EXPECT_EQ(s.field(), "gain");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace servotune::lti
