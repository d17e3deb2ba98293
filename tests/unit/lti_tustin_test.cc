// Transfer-function evaluation and the Tustin map with pre-warping.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/polynomial.h"
#include "servotune/sdk/lti/transfer_function.h"
#include "servotune/sdk/lti/tustin.h"

namespace servotune::lti {
namespace {

constexpr double kPi = std::numbers::pi;

double RelativeError(Complex a, Complex b) { return std::abs(a - b) / std::abs(b); }

Eigen::ArrayXd At(double f) { return Eigen::ArrayXd::Constant(1, f); }

TEST(Polynomial, RootsOfAKnownPolynomialSpanningDecades) {
  // (s + 10)(s + 2000)(s^2 + 2 0.01 w s + w^2), w = 2 pi 3000: coefficients span 1 .. 1e14.
  const double w = 2.0 * kPi * 3000.0;
  Eigen::VectorXcd roots(4);
  roots << -10.0, -2000.0, Complex(-0.01 * w, w * std::sqrt(1.0 - 1e-4)),
      Complex(-0.01 * w, -w * std::sqrt(1.0 - 1e-4));
  const Eigen::VectorXcd found = PolyRoots(PolyFromRoots(roots));
  ASSERT_EQ(found.size(), 4);
  for (const Complex& r : roots) {
    double best = 1e300;
    for (const Complex& f : found) best = std::min(best, std::abs(f - r) / std::abs(r));
    EXPECT_LT(best, 1e-10) << r;
  }
}

TEST(ContinuousTf, EvaluateHighOrderAtHighFrequency) {
  // (1/(s + 1))^30 at s = j 2 pi 1e6: each factor evaluated separately is the reference; expanding
  // the numerator and denominator powers of s would overflow nothing here but loses the low terms.
  ContinuousTf tf = ContinuousTf::Gain(1.0);
  ContinuousTf factor;
  factor.num = Eigen::VectorXd::Ones(1);
  factor.den = Eigen::Vector2d(1.0, 1.0);
  for (int i = 0; i < 30; ++i) tf = tf * factor;
  for (double f : {1e-3, 0.3, 1e3, 1e6}) {
    const Complex s(0.0, 2.0 * kPi * f);
    const Complex expected = std::pow(1.0 / (s + 1.0), 30);
    EXPECT_LT(RelativeError(tf.Evaluate(At(f))[0], expected), 1e-12) << f;
  }
}

TEST(ContinuousTf, SeriesAndParallel) {
  ContinuousTf a, b;
  a.num = Eigen::Vector2d(1.0, 3.0);
  a.den = Eigen::Vector3d(1.0, 0.4, 9.0);
  b.num = Eigen::VectorXd::Constant(1, 5.0);
  b.den = Eigen::Vector2d(1.0, 7.0);
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(6, 0.01, 5.0);
  const Eigen::ArrayXcd ha = a.Evaluate(f), hb = b.Evaluate(f);
  EXPECT_LT(((a * b).Evaluate(f) - ha * hb).abs().maxCoeff(), 1e-14);
  EXPECT_LT(((a + b).Evaluate(f) - (ha + hb)).abs().maxCoeff(), 1e-14);
}

TEST(Tustin, SectionMatchesScipyBilinear) {
  // Notch at 120 Hz (zeta 0.02 / 0.4), T_s = 1/4000, pre-warped at 120 Hz. Reference:
  // /usr/bin/python3, scipy 1.10.1: c = w/tan(w T/2); scipy.signal.bilinear([1, 2*.02*w, w*w], [1,
  // 2*.4*w, w*w], fs=c/2).
  const double t = 1.0 / 4000.0, w = 2.0 * kPi * 120.0;
  StatusOr<double> c = TustinConstant(t, 120.0);
  ASSERT_TRUE(c.ok());
  StatusOr<Biquad> b = TustinSection(Eigen::Vector3d(1.0, 2.0 * 0.02 * w, w * w),
                                     Eigen::Vector3d(1.0, 2.0 * 0.4 * w, w * w), *c);
  ASSERT_TRUE(b.ok());
  EXPECT_NEAR(b->b0, 0.9337599588527764, 1e-14);
  EXPECT_NEAR(b->b1, -1.8275918742854582, 1e-14);
  EXPECT_NEAR(b->b2, 0.9267873229425423, 1e-14);
  EXPECT_NEAR(b->a1, -1.8275918742854582, 1e-14);
  EXPECT_NEAR(b->a2, 0.8605472817953186, 1e-14);
}

// A sixth-order continuous transfer function: two lightly damped resonances, a real pole pair and
// a first-order zero (strictly proper).
ContinuousTf SixthOrder() {
  auto resonance = [](double f, double zeta) {
    const double w = 2.0 * kPi * f;
    ContinuousTf r;
    r.num = Eigen::VectorXd::Constant(1, w * w);
    r.den = Eigen::Vector3d(1.0, 2.0 * zeta * w, w * w);
    return r;
  };
  ContinuousTf tf = resonance(340.0, 0.01) * resonance(1250.0, 0.03);
  ContinuousTf rest;
  rest.num = Eigen::Vector2d(1.0 / (2.0 * kPi * 60.0), 1.0);
  rest.den = PolyFromRoots(Eigen::Vector2cd(-2.0 * kPi * 15.0, -2.0 * kPi * 900.0)) /
             (2.0 * kPi * 15.0 * 2.0 * kPi * 900.0);
  return tf * rest;
}

TEST(Tustin, PrewarpedResponseEqualsContinuousAtThePrewarpFrequency) {
  const double t = 1.0 / 8000.0;
  const ContinuousTf tf = SixthOrder();
  for (double f0 : {60.0, 340.0, 1250.0, 3000.0}) {
    StatusOr<BiquadCascade> d = Tustin(tf, t, f0);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    EXPECT_EQ(d->sections.size(), 3u);
    EXPECT_TRUE(d->Stable());
    EXPECT_LT(RelativeError(d->Evaluate(At(f0))[0], tf.Evaluate(At(f0))[0]), 1e-12) << f0;
    // Away from f0 the frequency axis is warped: a clear difference near the other resonance.
    const double other = f0 == 1250.0 ? 340.0 : 1250.0;
    EXPECT_GT(RelativeError(d->Evaluate(At(other))[0], tf.Evaluate(At(other))[0]), 1e-3) << f0;
  }
  // Without pre-warping the 1250 Hz resonance is off: the plain bilinear map misses it.
  StatusOr<BiquadCascade> plain = Tustin(tf, t, 0.0);
  ASSERT_TRUE(plain.ok());
  EXPECT_GT(RelativeError(plain->Evaluate(At(1250.0))[0], tf.Evaluate(At(1250.0))[0]), 0.1);
  // DC (s = 0 <-> z = 1) is preserved by every variant.
  EXPECT_LT(RelativeError(plain->Evaluate(At(0.0))[0], tf.Evaluate(At(0.0))[0]), 1e-12);
}

TEST(Tustin, DiscreteResponseIsTheContinuousOneAtTheEquivalentFrequency) {
  const double t = 1.0 / 8000.0, f0 = 340.0;
  const ContinuousTf tf = SixthOrder();
  StatusOr<BiquadCascade> d = Tustin(tf, t, f0);
  StatusOr<double> c = TustinConstant(t, f0);
  ASSERT_TRUE(d.ok() && c.ok());
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(200, 1.0, 3900.0);
  const Eigen::ArrayXcd hd = d->Evaluate(f);
  const Eigen::ArrayXcd hc = tf.Evaluate(TustinEquivalentFrequencyHz(f, t, *c));
  EXPECT_LT(((hd - hc).abs() / hc.abs()).maxCoeff(), 1e-10);
}

TEST(Tustin, RootsAndPolynomialSubstitutionAgree) {
  // A third-order TF (one first-order section): the two paths agree to round-off.
  ContinuousTf third;
  third.num = Eigen::Vector2d(0.002, 1.0);
  third.den =
      PolyFromRoots(Eigen::Vector3cd(-300.0, Complex(-80.0, 2000.0), Complex(-80.0, -2000.0)));
  third.num *= third.den[3];
  const double t = 1.0 / 8000.0;
  const Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(300, 1.0, 3990.0);
  {
    StatusOr<BiquadCascade> cascade = Tustin(third, t, 300.0);
    StatusOr<DiscreteTf> direct = TustinTf(third, t, 300.0);
    ASSERT_TRUE(cascade.ok() && direct.ok());
    EXPECT_TRUE(cascade->Stable());
    const Eigen::ArrayXcd a = cascade->Evaluate(f), b = direct->Evaluate(f);
    EXPECT_LT(((a - b).abs() / b.abs()).maxCoeff(), 1e-11);
  }
  // The sixth-order TF: the expanded polynomial in z^-1 is ill-conditioned (poles at 15 Hz cluster
  // at z = 1), so the direct form is only good to ~1e-6 while the cascade is exact to 1e-10 (see
  // DiscreteResponseIsTheContinuousOneAtTheEquivalentFrequency); this checks the grouping only.
  StatusOr<BiquadCascade> cascade = Tustin(SixthOrder(), t, 1250.0);
  StatusOr<DiscreteTf> direct = TustinTf(SixthOrder(), t, 1250.0);
  ASSERT_TRUE(cascade.ok() && direct.ok());
  const Eigen::ArrayXcd a = cascade->Evaluate(f), b = direct->Evaluate(f);
  EXPECT_LT(((a - b).abs() / b.abs()).maxCoeff(), 1e-5);
}

TEST(Tustin, IntegratorAndProperTransferFunctions) {
  // 1/s by Tustin without pre-warp: (T/2) (1 + z^-1) / (1 - z^-1).
  ContinuousTf integrator;
  integrator.num = Eigen::VectorXd::Ones(1);
  integrator.den = Eigen::Vector2d(1.0, 0.0);
  const double t = 1e-3;
  StatusOr<BiquadCascade> d = Tustin(integrator, t, 0.0);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->sections.size(), 1u);
  const Biquad& b = d->sections[0];
  EXPECT_NEAR(d->gain * b.b0, t / 2.0, 1e-18);
  EXPECT_NEAR(d->gain * b.b1, t / 2.0, 1e-18);
  EXPECT_EQ(b.b2, 0.0);
  EXPECT_DOUBLE_EQ(b.a1, -1.0);
  EXPECT_EQ(b.a2, 0.0);
  // The same through TustinSection directly, and a first-order section must not gain a pole at -1.
  StatusOr<Biquad> lp =
      TustinSection(Eigen::Vector3d(0.0, 0.0, 100.0), Eigen::Vector3d(0.0, 1.0, 100.0), 2.0 / t);
  ASSERT_TRUE(lp.ok());
  EXPECT_EQ(lp->a2, 0.0);
  EXPECT_EQ(lp->b2, 0.0);
}

TEST(Tustin, BadInputsAreNamed) {
  ContinuousTf improper;
  improper.num = Eigen::Vector3d(1.0, 0.0, 0.0);
  improper.den = Eigen::Vector2d(1.0, 1.0);
  EXPECT_EQ(Tustin(improper, 1e-3, 0.0).status().field(), "tf.num");
  EXPECT_EQ(Tustin(SixthOrder(), 1e-3, 500.0).status().field(), "prewarp_hz");  // = Nyquist
  EXPECT_EQ(Tustin(SixthOrder(), 1e-3, -1.0).status().field(), "prewarp_hz");
  EXPECT_EQ(Tustin(SixthOrder(), 0.0, 10.0).status().field(), "sample_time_s");
  EXPECT_EQ(Tustin(SixthOrder(), std::nan(""), 10.0).status().field(), "sample_time_s");
  ContinuousTf nan_tf = SixthOrder();
  nan_tf.den[2] = std::nan("");
  const Status s = Tustin(nan_tf, 1e-3, 0.0).status();
  EXPECT_EQ(s.field(), "tf.den[2]");
  EXPECT_NE(s.message().find("NaN"), std::string::npos);
  ContinuousTf zero_lead = SixthOrder();
  zero_lead.den[0] = 0.0;
  EXPECT_EQ(zero_lead.Validate().field(), "tf.den[0]");
}

}  // namespace
}  // namespace servotune::lti
