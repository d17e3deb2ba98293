// SISO margins from FRF data against closed forms of analytic loops (every crossing, the delay
// margin, the upper and lower gain margins of a conditionally stable loop), the margins of the
// characteristic loci of a coupled loop whose eigenvalues are known, and the circle condition of
// M 7.14-7.15 against its geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <vector>

#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/v1/common.pb.h"

namespace servotune::mimo {
namespace {

using C = std::complex<double>;
constexpr double kPi = std::numbers::pi;
using Loop = std::function<C(C)>;  // L(s), s in rad/s

Eigen::ArrayXd LogGrid(double f_lo, double f_hi, int points) {
  return Eigen::ArrayXd::LinSpaced(points, std::log10(f_lo), std::log10(f_hi))
      .unaryExpr([](double e) { return std::pow(10.0, e); });
}

Eigen::ArrayXcd Evaluate(const Loop& loop, const Eigen::ArrayXd& f_hz) {
  Eigen::ArrayXcd v(f_hz.size());
  for (Eigen::Index k = 0; k < f_hz.size(); ++k) v[k] = loop(C(0.0, 2.0 * kPi * f_hz[k]));
  return v;
}

// Independent reference: the roots of g(f) = 0 on [f_lo, f_hi], bracketed on a fine scan of the
// analytic function and refined by bisection to machine precision.
std::vector<double> Roots(const std::function<double(double)>& g, double f_lo, double f_hi) {
  std::vector<double> roots;
  const int scan = 200000;
  double a = f_lo, ga = g(a);
  for (int i = 1; i <= scan; ++i) {
    const double b = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / scan);
    const double gb = g(b);
    if ((ga > 0.0) != (gb > 0.0)) {
      double lo = a, hi = b, glo = ga;
      for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
        const double mid = 0.5 * (lo + hi);
        const double gm = g(mid);
        if ((gm > 0.0) == (glo > 0.0)) {
          lo = mid;
          glo = gm;
        } else {
          hi = mid;
        }
      }
      roots.push_back(0.5 * (lo + hi));
    }
    a = b;
    ga = gb;
  }
  return roots;
}

C At(const Loop& loop, double f_hz) { return loop(C(0.0, 2.0 * kPi * f_hz)); }

// The delay margin of a gain crossover at f_hz with phase margin pm_deg, written out from its
// definition: the lag that turns L(j w_c) onto -1 is pm_deg, or 360 deg + pm_deg when negative.
double DelayMarginS(double pm_deg, double f_hz) {
  return (pm_deg >= 0.0 ? pm_deg : pm_deg + 360.0) * kPi / 180.0 / (2.0 * kPi * f_hz);
}

TEST(MimoMargins, IntegratorFirstOrderLoopMatchesClosedForm) {
  // L = k / (s (s + a)): |L| = 1 at w_c^2 = (sqrt(a^4 + 4 k^2) - a^2) / 2, PM = 90 - atan(w_c / a),
  // the phase tends to -180 deg without crossing it: GM = +inf.
  const double k = 400.0, a = 8.0;
  const Loop loop = [&](C s) { return k / (s * (s + a)); };
  const Eigen::ArrayXd f = LogGrid(0.013, 97.0, 20000);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const double wc = std::sqrt((std::sqrt(std::pow(a, 4) + 4.0 * k * k) - a * a) / 2.0);
  ASSERT_EQ(m->gain_crossings.size(), 1u);
  EXPECT_NEAR(m->gain_crossover_hz, wc / (2.0 * kPi), 1e-6);
  EXPECT_NEAR(m->phase_margin_deg, 90.0 - std::atan(wc / a) * 180.0 / kPi, 1e-6);
  EXPECT_TRUE(m->phase_crossings.empty());
  EXPECT_TRUE(std::isinf(m->gain_margin_db) && m->gain_margin_db > 0.0);
  EXPECT_EQ(m->phase_crossover_hz, 0.0);
}

TEST(MimoMargins, ThirdOrderLoopMatchesClosedForm) {
  // L = k / (s (s + a) (s + b)): phase -180 deg at w_p = sqrt(a b) where |L| = k / (a b (a + b)),
  // so GM = 20 log10(a b (a + b) / k); |L| = 1 where w^2 (w^2 + a^2)(w^2 + b^2) = k^2.
  const double k = 1500.0, a = 5.0, b = 40.0;
  const Loop loop = [&](C s) { return k / (s * (s + a) * (s + b)); };
  const Eigen::ArrayXd f = LogGrid(0.011, 113.0, 20000);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok()) << m.status().ToString();

  ASSERT_EQ(m->phase_crossings.size(), 1u);
  EXPECT_NEAR(m->phase_crossover_hz, std::sqrt(a * b) / (2.0 * kPi), 1e-6);
  EXPECT_NEAR(m->gain_margin_db, 20.0 * std::log10(a * b * (a + b) / k), 1e-6);

  // Gain crossover by Newton on the polynomial in x = w^2 (independent of the FRF code).
  double x = 1.0;
  for (int it = 0; it < 100; ++it) {
    const double p = x * (x + a * a) * (x + b * b) - k * k;
    const double dp = (x + a * a) * (x + b * b) + x * (x + b * b) + x * (x + a * a);
    x -= p / dp;
  }
  const double wc = std::sqrt(x);
  ASSERT_EQ(m->gain_crossings.size(), 1u);
  EXPECT_NEAR(m->gain_crossover_hz, wc / (2.0 * kPi), 1e-6);
  EXPECT_NEAR(m->phase_margin_deg, 90.0 - (std::atan(wc / a) + std::atan(wc / b)) * 180.0 / kPi,
              1e-6);

  // Modulus margin on the grid: the grid minimum of |1 + L|, checked against a brute-force scan.
  double best = 1e300;
  for (Eigen::Index i = 0; i < f.size(); ++i) best = std::min(best, std::abs(1.0 + At(loop, f[i])));
  EXPECT_DOUBLE_EQ(m->modulus_margin, best);
  EXPECT_NEAR(m->peak_sensitivity_db, -20.0 * std::log10(best), 1e-12);
}

TEST(MimoMargins, MultipleCrossingsAllReportedAndWorstChosen) {
  // A lightly damped resonance above the crossover lifts |L| over 1 again: three gain crossovers,
  // and the resonance's phase swing adds phase crossovers. Reference: bisection on the analytic L.
  // Linear interpolation in log f errs by about h^2/8 |y''| with h the log-frequency step; near a
  // resonance of damping zeta, |y''| ~ 1/zeta^2 = 625, so with h = 2.1e-4 the margins read off the
  // interpolated curve are good to ~2e-4 deg (dB), the crossing frequencies to ~1e-6 relative.
  const double margin_tolerance = 3e-4;
  const double k = 3000.0, a = 20.0, wr = 2.0 * kPi * 20.0;
  const Loop loop = [&](C s) {
    return k / (s * (s + a)) * (s * s + 2.0 * 0.4 * wr * s + wr * wr) /
           (s * s + 2.0 * 0.04 * wr * s + wr * wr);
  };
  const double f_lo = 0.05, f_hi = 200.0;
  const Eigen::ArrayXd f = LogGrid(f_lo, f_hi, 40000);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok()) << m.status().ToString();

  const std::vector<double> gain_roots =
      Roots([&](double fh) { return std::log(std::abs(At(loop, fh))); }, f_lo, f_hi);
  ASSERT_EQ(gain_roots.size(), 3u);
  ASSERT_EQ(m->gain_crossings.size(), gain_roots.size());
  double worst_pm = 1e300, worst_pm_hz = 0.0;
  for (size_t i = 0; i < gain_roots.size(); ++i) {
    EXPECT_NEAR(m->gain_crossings[i].freq_hz, gain_roots[i], 1e-6 * gain_roots[i]);
    const double pm = std::arg(-At(loop, gain_roots[i])) * 180.0 / kPi;  // 180 + arg L, wrapped
    EXPECT_NEAR(m->gain_crossings[i].margin, pm, margin_tolerance);
    // DM = PM / (360 f_c): the PM's error over 360 f_c plus the crossover's relative error.
    const double dm_s = DelayMarginS(pm, gain_roots[i]);
    EXPECT_NEAR(m->gain_crossings[i].delay_margin_s, dm_s,
                margin_tolerance / (360.0 * gain_roots[i]) + 1e-6 * dm_s);
    if (std::abs(pm) < std::abs(worst_pm)) {
      worst_pm = pm;
      worst_pm_hz = gain_roots[i];
    }
  }
  EXPECT_NEAR(m->phase_margin_deg, worst_pm, margin_tolerance);
  EXPECT_NEAR(m->gain_crossover_hz, worst_pm_hz, 1e-6 * worst_pm_hz);

  // Phase crossovers: Im L = 0 with Re L < 0.
  std::vector<double> phase_roots;
  for (double r : Roots([&](double fh) { return At(loop, fh).imag(); }, f_lo, f_hi))
    if (At(loop, r).real() < 0.0) phase_roots.push_back(r);
  ASSERT_FALSE(phase_roots.empty());
  ASSERT_EQ(m->phase_crossings.size(), phase_roots.size());
  double worst_gm = 1e300;
  for (size_t i = 0; i < phase_roots.size(); ++i) {
    EXPECT_NEAR(m->phase_crossings[i].freq_hz, phase_roots[i], 1e-6 * phase_roots[i]);
    const double gm = -20.0 * std::log10(std::abs(At(loop, phase_roots[i])));
    EXPECT_NEAR(m->phase_crossings[i].margin, gm, margin_tolerance);
    if (std::abs(gm) < std::abs(worst_gm)) worst_gm = gm;
  }
  EXPECT_NEAR(m->gain_margin_db, worst_gm, margin_tolerance);
}

TEST(MimoMargins, IntegratorWithADelayHasTheClosedFormDelayMargin) {
  // L = (w_c / s) e^{-s T}: |L| = 1 exactly at w_c, arg L = -90 deg - w T, so PM = 90 deg - w_c T
  // and the delay margin is the delay still to add, pi / (2 w_c) - T. The phase passes
  // -180 deg - m 360 deg at w_m = (pi/2 + 2 pi m) / T, i.e. f_m = (1/4 + m) / T, every one with
  // |L| = w_c / w_m < 1: upper gain margins 20 log10(w_m / w_c), no lower one.
  const double fc = 20.0, delay = 2e-3, wc = 2.0 * kPi * fc;
  const Loop loop = [&](C s) { return wc / s * std::exp(-s * delay); };
  const Eigen::ArrayXd f = LogGrid(0.1, 2000.0, 40000);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_EQ(m->gain_crossings.size(), 1u);
  EXPECT_NEAR(m->gain_crossover_hz, fc, 1e-9 * fc);  // a power law: interpolated exactly
  const double pm_deg = 90.0 - wc * delay * 180.0 / kPi;
  EXPECT_NEAR(m->phase_margin_deg, pm_deg, 1e-6);
  const double dm_s = kPi / (2.0 * wc) - delay;
  EXPECT_NEAR(m->gain_crossings[0].delay_margin_s, dm_s, 1e-10);
  EXPECT_NEAR(m->delay_margin_s, dm_s, 1e-10);
  EXPECT_EQ(m->delay_margin_hz, m->gain_crossover_hz);

  ASSERT_EQ(m->phase_crossings.size(), 4u);  // 125, 625, 1125, 1625 Hz below 2 kHz
  for (size_t i = 0; i < m->phase_crossings.size(); ++i) {
    const double fm = (0.25 + static_cast<double>(i)) / delay;
    EXPECT_NEAR(m->phase_crossings[i].freq_hz, fm, 1e-6 * fm);
    EXPECT_NEAR(m->phase_crossings[i].margin, 20.0 * std::log10(fm / fc), 1e-6);
  }
  EXPECT_NEAR(m->upper_gain_margin_db, 20.0 * std::log10(0.25 / delay / fc), 1e-6);
  EXPECT_NEAR(m->upper_phase_crossover_hz, 0.25 / delay, 1e-6 * 0.25 / delay);
  EXPECT_TRUE(std::isinf(m->lower_gain_margin_db));
  EXPECT_FALSE(m->ConditionallyStable());
}

TEST(MimoMargins, ConditionallyStableLoopHasBothGainMargins) {
  // L = k (s + a)^2 / (s^3 (1 + s/b)^2): arg L = -270 deg + 2 atan(w/a) - 2 atan(w/b), which is
  // -180 deg where atan(w/a) - atan(w/b) = 45 deg, i.e. w^2 - (b - a) w + a b = 0. The lower root
  // has |L| > 1 (a gain reduction by 20 log10 |L| puts L on -1: conditionally stable), the upper
  // one |L| < 1 (the usual gain margin).
  const double k = 200.0, a = 10.0, b = 1000.0;  // [rad/s]
  const Loop loop = [&](C s) {
    return k * (s + a) * (s + a) / (s * s * s * (1.0 + s / b) * (1.0 + s / b));
  };
  const double root = std::sqrt((b - a) * (b - a) - 4.0 * a * b);
  const double w_lower = ((b - a) - root) / 2.0, w_upper = ((b - a) + root) / 2.0;
  const auto gain = [&](double w) {
    return k * (w * w + a * a) / (w * w * w * (1.0 + w * w / (b * b)));
  };
  const double lower_db = 20.0 * std::log10(gain(w_lower));
  const double upper_db = -20.0 * std::log10(gain(w_upper));
  ASSERT_GT(lower_db, 0.0);
  ASSERT_GT(upper_db, 0.0);

  const double f_lo = 0.02, f_hi = 20000.0;
  const Eigen::ArrayXd f = LogGrid(f_lo, f_hi, 60000);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  ASSERT_EQ(m->phase_crossings.size(), 2u);
  EXPECT_NEAR(m->phase_crossings[0].freq_hz, w_lower / (2.0 * kPi), 1e-6 * w_lower);
  EXPECT_NEAR(m->phase_crossings[0].margin, -lower_db, 1e-6);
  EXPECT_NEAR(m->phase_crossings[1].freq_hz, w_upper / (2.0 * kPi), 1e-6 * w_upper);
  EXPECT_NEAR(m->phase_crossings[1].margin, upper_db, 1e-6);
  EXPECT_NEAR(m->lower_gain_margin_db, lower_db, 1e-6);
  EXPECT_NEAR(m->lower_phase_crossover_hz, w_lower / (2.0 * kPi), 1e-6 * w_lower);
  EXPECT_NEAR(m->upper_gain_margin_db, upper_db, 1e-6);
  EXPECT_NEAR(m->upper_phase_crossover_hz, w_upper / (2.0 * kPi), 1e-6 * w_upper);
  EXPECT_TRUE(m->ConditionallyStable());

  // One gain crossover between the two; reference by bisection on the analytic |L|.
  const std::vector<double> gain_roots =
      Roots([&](double fh) { return std::log(gain(2.0 * kPi * fh)); }, f_lo, f_hi);
  ASSERT_EQ(gain_roots.size(), 1u);
  ASSERT_EQ(m->gain_crossings.size(), 1u);
  const double wc = 2.0 * kPi * gain_roots[0];
  const double pm_deg = -90.0 + 2.0 * (std::atan(wc / a) - std::atan(wc / b)) * 180.0 / kPi;
  EXPECT_NEAR(m->gain_crossover_hz, gain_roots[0], 1e-6 * gain_roots[0]);
  EXPECT_NEAR(m->phase_margin_deg, pm_deg, 1e-6);
  const double dm_s = DelayMarginS(pm_deg, gain_roots[0]);
  EXPECT_NEAR(m->delay_margin_s, dm_s, 1e-6 / (360.0 * gain_roots[0]) + 1e-6 * dm_s);
}

TEST(MimoMargins, LociOfACoupledLoopHaveTheMarginsOfItsEigenvalues) {
  // L(j w) = T diag(l_1, l_2) T^-1 with a constant real T: the loop is fully coupled, but its
  // eigenvalues are exactly l_1 and l_2, so each tracked locus must have the closed-form margins
  // of one of them. l_1 = k / (s (s + a) (s + b)) (ThirdOrderLoop above), l_2 = (w_c / s) e^{-s T}.
  const double k = 1500.0, a = 5.0, b = 40.0, fc = 20.0, delay = 2e-3, wc = 2.0 * kPi * fc;
  const Loop l1 = [&](C s) { return k / (s * (s + a) * (s + b)); };
  const Loop l2 = [&](C s) { return wc / s * std::exp(-s * delay); };
  const Eigen::ArrayXd f = LogGrid(0.011, 2000.0, 40000);
  Eigen::Matrix2cd t, t_inv;
  t << 1.0, 0.5, -0.3, 1.0;
  t_inv = t.inverse();
  frf::Frf loop(f, 2, 2);
  for (int i = 0; i < f.size(); ++i) {
    Eigen::Matrix2cd d = Eigen::Matrix2cd::Zero();
    d(0, 0) = At(l1, f[i]);
    d(1, 1) = At(l2, f[i]);
    loop.set(i, t * d * t_inv);
  }
  auto loci = TrackCharacteristicLoci(loop);
  ASSERT_TRUE(loci.ok()) << loci.status().ToString();
  auto margins = LociMargins(*loci);
  ASSERT_TRUE(margins.ok()) << margins.status().ToString();
  ASSERT_EQ(margins->size(), 2u);
  // Which locus is l_1: the one that starts at l_1's value.
  const int first = std::abs(loci->eigenvalues(0, 0) - At(l1, f[0])) <
                            std::abs(loci->eigenvalues(0, 1) - At(l1, f[0]))
                        ? 0
                        : 1;
  const LoopMargins& m1 = (*margins)[first];
  const LoopMargins& m2 = (*margins)[1 - first];

  ASSERT_EQ(m1.phase_crossings.size(), 1u);
  EXPECT_NEAR(m1.upper_gain_margin_db, 20.0 * std::log10(a * b * (a + b) / k), 1e-5);
  EXPECT_NEAR(m1.upper_phase_crossover_hz, std::sqrt(a * b) / (2.0 * kPi), 1e-6);
  EXPECT_FALSE(m1.ConditionallyStable());
  ASSERT_EQ(m1.gain_crossings.size(), 1u);
  double x = 1.0;  // |l_1| = 1: x (x + a^2)(x + b^2) = k^2 in x = w^2, by Newton
  for (int it = 0; it < 100; ++it)
    x -= (x * (x + a * a) * (x + b * b) - k * k) /
         ((x + a * a) * (x + b * b) + x * (x + b * b) + x * (x + a * a));
  const double w1 = std::sqrt(x);
  const double pm1 = 90.0 - (std::atan(w1 / a) + std::atan(w1 / b)) * 180.0 / kPi;
  EXPECT_NEAR(m1.gain_crossover_hz, w1 / (2.0 * kPi), 1e-6);
  EXPECT_NEAR(m1.phase_margin_deg, pm1, 1e-5);
  const double dm1 = DelayMarginS(pm1, w1 / (2.0 * kPi));
  EXPECT_NEAR(m1.delay_margin_s, dm1, 1e-5 * 2.0 * kPi / (360.0 * w1) + 1e-6 * dm1);

  ASSERT_EQ(m2.gain_crossings.size(), 1u);
  EXPECT_NEAR(m2.gain_crossover_hz, fc, 1e-6 * fc);
  EXPECT_NEAR(m2.delay_margin_s, kPi / (2.0 * wc) - delay, 1e-9);
  EXPECT_NEAR(m2.upper_gain_margin_db, 20.0 * std::log10(0.25 / delay / fc), 1e-5);
  ASSERT_EQ(m2.phase_crossings.size(), 4u);
}

TEST(MimoMargins, NoCrossingGivesInfiniteMargins) {
  // |L| < 1 everywhere and the phase stays above -180 deg.
  const Loop loop = [](C s) { return 0.5 / (1.0 + s / 10.0); };
  const Eigen::ArrayXd f = LogGrid(0.1, 100.0, 300);
  auto m = SisoMargins(f, Evaluate(loop, f));
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->gain_crossings.empty());
  EXPECT_TRUE(m->phase_crossings.empty());
  EXPECT_EQ(m->gain_margin_db, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m->phase_margin_deg, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m->delay_margin_s, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m->upper_gain_margin_db, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m->lower_gain_margin_db, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(m->ConditionallyStable());
  EXPECT_GT(m->modulus_margin, 1.0);

  servotune::v1::Margins proto;
  ToProto(*m, &proto);
  EXPECT_EQ(proto.gain_margin_db(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(proto.phase_margin_deg(), std::numeric_limits<double>::infinity());
  EXPECT_EQ(proto.gain_crossover_hz(), 0.0);
  EXPECT_EQ(proto.modulus_margin(), m->modulus_margin);
}

TEST(MimoMargins, FrfOverloadUsesTheDiagonalLoopAndFillsProto) {
  const double k = 1500.0, a = 5.0, b = 40.0;
  const Loop loop = [&](C s) { return k / (s * (s + a) * (s + b)); };
  const Eigen::ArrayXd f = LogGrid(0.01, 100.0, 5000);
  frf::Frf l(f, 2, 2);
  l.entry(1, 1) = Evaluate(loop, f);
  l.entry(0, 0) = Evaluate([](C s) { return 2.0 / s; }, f);
  auto m = SisoMargins(l, 1);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  auto direct = SisoMargins(f, l.entry(1, 1));
  EXPECT_EQ(m->gain_margin_db, direct->gain_margin_db);
  servotune::v1::Margins proto;
  ToProto(*m, &proto);
  EXPECT_EQ(proto.gain_margin_db(), m->gain_margin_db);
  EXPECT_EQ(proto.phase_crossover_hz(), m->phase_crossover_hz);
  EXPECT_EQ(proto.phase_margin_deg(), m->phase_margin_deg);
  EXPECT_EQ(proto.gain_crossover_hz(), m->gain_crossings.front().freq_hz);
  EXPECT_EQ(proto.modulus_margin_hz(), m->modulus_margin_hz);
  EXPECT_EQ(proto.peak_sensitivity_db(), m->peak_sensitivity_db);

  auto bad = SisoMargins(l, 2);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "l");
}

TEST(MimoMargins, RejectsBadInputNamingTheField) {
  Eigen::ArrayXd f(3);
  f << 1.0, 2.0, 2.0;
  Eigen::ArrayXcd l = Eigen::ArrayXcd::Ones(3);
  auto r = SisoMargins(f, l);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().field(), "freq_hz[2]");
  f << 1.0, 2.0, 3.0;
  l[1] = C(std::nan(""), 0.0);
  r = SisoMargins(f, l);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().field(), "loop[1]");
  r = SisoMargins(f, Eigen::ArrayXcd::Ones(2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().field(), "loop");
}

TEST(MimoCircle, CentreAndRadiusFromSixDbThirtyDeg) {
  const double gm_db = 6.0, pm_deg = 30.0;
  auto c = MarginCircleFrom(gm_db, pm_deg);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  const double g = std::pow(10.0, gm_db / 20.0), cp = std::cos(pm_deg * kPi / 180.0);
  // (7.14), (7.15)
  EXPECT_NEAR(c->sigma, (g * g - 1.0) / (2.0 * g * (g * cp - 1.0)), 1e-14);
  EXPECT_NEAR(c->radius,
              ((g - 1.0) * (g - 1.0) + 2.0 * g * (1.0 - cp)) / (2.0 * g * (g * cp - 1.0)), 1e-14);
  // Geometry: the circle passes through -1/g_m (gain margin) and through the unit-circle point at
  // -180 deg + Phi_m (phase margin).
  EXPECT_NEAR(std::abs(C(-1.0 / g, 0.0) + c->sigma), c->radius, 1e-12);
  EXPECT_NEAR(std::abs(std::polar(1.0, -kPi + pm_deg * kPi / 180.0) + c->sigma), c->radius, 1e-12);
  // -1 lies inside.
  EXPECT_LT(std::abs(C(-1.0, 0.0) + c->sigma), c->radius);
}

TEST(MimoCircle, DistanceOfALoop) {
  auto c = MarginCircleFrom(4.0, 20.0);
  ASSERT_TRUE(c.ok());
  Eigen::ArrayXd f(3);
  f << 1.0, 2.0, 3.0;
  Eigen::ArrayXcd l(3);
  l << C(-c->sigma + 3.0 * c->radius, 0.0), C(-c->sigma, 2.0 * c->radius), C(-c->sigma, 5.0);
  auto d = CircleDistance(f, l, *c);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->value, c->radius, 1e-12);
  EXPECT_EQ(d->index, 1);
  EXPECT_EQ(d->freq_hz, 2.0);
}

TEST(MimoCircle, RejectsMarginsWithoutACircle) {
  EXPECT_EQ(MarginCircleFrom(0.0, 30.0).status().field(), "gain_margin_db");
  EXPECT_EQ(MarginCircleFrom(6.0, 95.0).status().field(), "phase_margin_deg");
  // g_m cos(Phi_m) <= 1: 1 dB with 60 deg.
  EXPECT_EQ(MarginCircleFrom(1.0, 60.0).status().field(), "phase_margin_deg");
}

}  // namespace
}  // namespace servotune::mimo
