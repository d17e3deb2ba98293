// The filter families: analytic properties of each, discrete realisations against their
// continuous/affine forms, the proto Filter, and parameter validation.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/tustin.h"

namespace servotune::lti {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::ArrayXd At(double f) { return Eigen::ArrayXd::Constant(1, f); }
double MaxRelativeError(const Eigen::ArrayXcd& a, const Eigen::ArrayXcd& b) {
  return ((a - b).abs() / b.abs()).maxCoeff();
}

TEST(Notch, DepthAtTheNotchFrequencyIsTheDampingRatio) {
  for (auto [zn, zd] : {std::pair{0.01, 0.5}, {0.0, 0.3}, {0.2, 0.05}}) {
    const NotchFilter notch = NotchFilter::AtFrequency(750.0, zn, zd);
    ASSERT_TRUE(notch.Validate().ok());
    // H (14) at s = j w: (2 zeta_num j w^2) / (2 zeta_den j w^2).
    EXPECT_NEAR(std::abs(notch.Evaluate(At(750.0))[0]), zn / zd, 1e-12 * zn / zd + 1e-15);
    StatusOr<BiquadCascade> d = notch.Discrete(1.0 / 10000.0);
    ASSERT_TRUE(d.ok());
    const Complex h = d->Evaluate(At(750.0))[0];
    EXPECT_NEAR(std::abs(h), zn / zd, 1e-12 * zn / zd + 1e-14);
    if (zn > 0.0) {
      EXPECT_NEAR(std::arg(h), 0.0, 1e-12);
    }
    EXPECT_NEAR(std::abs(d->Evaluate(At(0.0))[0]), 1.0, 1e-14);  // unity at DC
  }
  // Different numerator and denominator frequencies (H (14) has both): DC gain w_num^2 / w_den^2.
  const NotchFilter skewed{700.0, 800.0, 0.02, 0.3};
  EXPECT_NEAR(std::abs(skewed.Evaluate(At(0.0))[0]), std::pow(700.0 / 800.0, 2), 1e-14);
}

TEST(Peak, HeightIsRhoOverEtaAndAffineBasesReproduceTheFilter) {
  const PeakFilter peak{6.5, 0.02, 0.004};  // M (7.1), a peak of 5 at 6.5 Hz
  EXPECT_NEAR(std::abs(peak.Evaluate(At(6.5))[0]), 5.0, 5e-12);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(1000, 1.0, 500.0);
  StatusOr<PeakFilter::Bases> continuous = PeakFilter::AffineBases(6.5, grid, 0.0);
  ASSERT_TRUE(continuous.ok());
  const Eigen::ArrayXcd f =
      continuous->numerator.At(peak.rho) / continuous->denominator.At(peak.eta);
  EXPECT_LT(MaxRelativeError(f, peak.Evaluate(grid)), 1e-12);
  // As implemented at T_s = 1/2000: the affine form equals the biquad's response on the grid. A
  // 6.5 Hz resonance with eta = 0.004 at 2 kHz has its poles 1.6e-4 from z = 1: rounding a1, a2 to
  // doubles alone perturbs the response near the peak by ~1e-16 / |1 + a1 z^-1 + a2 z^-2| ~ 1e-11
  // relative, so that is what any biquad realisation of this filter can reach.
  const double t = 1.0 / 2000.0;
  StatusOr<PeakFilter::Bases> discrete = PeakFilter::AffineBases(6.5, grid, t);
  StatusOr<BiquadCascade> biquad = peak.Discrete(t);
  ASSERT_TRUE(discrete.ok() && biquad.ok());
  const Eigen::ArrayXcd fd = discrete->numerator.At(peak.rho) / discrete->denominator.At(peak.eta);
  EXPECT_LT(MaxRelativeError(fd, biquad->Evaluate(grid)), 1e-9);
  // ... and, pre-warped at 6.5 Hz, the peak is where and as high as designed.
  EXPECT_NEAR(std::abs(biquad->Evaluate(At(6.5))[0]), 5.0, 5e-11);
  StatusOr<PeakFilter::Bases> at_peak = PeakFilter::AffineBases(6.5, At(6.5), t);
  EXPECT_NEAR(std::abs(at_peak->numerator.At(peak.rho)[0] / at_peak->denominator.At(peak.eta)[0]),
              5.0, 5e-12);
  // Away from 6.5 Hz the warping shows: at 400 Hz the discrete and continuous forms differ.
  EXPECT_GT(
      std::abs(std::abs(biquad->Evaluate(At(400.0))[0]) - std::abs(peak.Evaluate(At(400.0))[0])),
      1e-9);
}

std::vector<ResonantTerm> HddTerms() {
  // Eight terms spread over the HDD band, T_s = 1/50400 (Nyquist 25.2 kHz).
  const double f[] = {1150.0, 2300.0, 3470.0, 5200.0, 7800.0, 11000.0, 15500.0, 21000.0};
  std::vector<ResonantTerm> terms;
  for (int i = 0; i < 8; ++i)
    terms.push_back({f[i], 0.05, 0.3 * std::cos(0.7 * i), 0.2 * std::sin(1.3 * i + 0.4)});
  return terms;
}

TEST(Resonant, ZeroWeightsGiveExactlyOne) {
  ResonantFilter filter{HddTerms()};
  for (ResonantTerm& t : filter.terms) t.rho1 = t.rho2 = 0.0;
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(500, 100.0, 25100.0);
  const Eigen::ArrayXcd h = filter.Evaluate(grid);
  for (Eigen::Index k = 0; k < h.size(); ++k) ASSERT_EQ(h[k], Complex(1.0, 0.0));
  StatusOr<BiquadCascade> d = filter.Discrete(1.0 / 50400.0);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d->sections.empty());
  EXPECT_EQ(d->gain, 1.0);
  const Eigen::ArrayXcd hd = d->Evaluate(grid);
  for (Eigen::Index k = 0; k < hd.size(); ++k) ASSERT_EQ(hd[k], Complex(1.0, 0.0));
  const ContinuousTf tf = filter.Continuous();
  EXPECT_EQ(tf.num.size(), 1);
  EXPECT_EQ(tf.num[0], 1.0);
  EXPECT_EQ(tf.den.size(), 1);
}

TEST(Resonant, ValueAtTheTermFrequencySetsGainAndPhase) {
  // At s = j w_i the term is rho1 - j rho2 / (2 zeta).
  const ResonantFilter filter{{{3000.0, 0.05, 0.4, -0.1}}};
  const Complex expected(1.0 + 0.4, 0.1 / (2.0 * 0.05));
  EXPECT_LT(std::abs(filter.Evaluate(At(3000.0))[0] - expected), 1e-12);
  StatusOr<BiquadCascade> d = filter.Discrete(1.0 / 50400.0);
  ASSERT_TRUE(d.ok());
  EXPECT_LT(std::abs(d->Evaluate(At(3000.0))[0] - expected), 1e-11);  // pre-warped at w_i
}

TEST(Resonant, DiscreteCascadeEqualsTheSumOfTheBasesAsImplemented) {
  const ResonantFilter filter{HddTerms()};
  const double t = 1.0 / 50400.0;
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(2501, 100.0, 25100.0);
  StatusOr<std::vector<ResonantFilter::Basis>> bases = filter.Bases(grid, t);
  StatusOr<BiquadCascade> d = filter.Discrete(t);
  ASSERT_TRUE(bases.ok() && d.ok()) << d.status().ToString();
  EXPECT_EQ(d->sections.size(), 8u);
  EXPECT_TRUE(d->Stable());
  Eigen::ArrayXcd sum = Eigen::ArrayXcd::Ones(grid.size());
  for (size_t i = 0; i < filter.terms.size(); ++i)
    sum += filter.terms[i].rho1 * (*bases)[i].rho1 + filter.terms[i].rho2 * (*bases)[i].rho2;
  EXPECT_LT(MaxRelativeError(d->Evaluate(grid), sum), 1e-9);
  // Each basis as implemented is exact at its own frequency (pre-warped there).
  StatusOr<std::vector<ResonantFilter::Basis>> continuous = filter.Bases(grid, 0.0);
  for (size_t i = 0; i < filter.terms.size(); ++i) {
    const Eigen::ArrayXd fi = At(filter.terms[i].frequency_hz);
    StatusOr<std::vector<ResonantFilter::Basis>> bd = filter.Bases(fi, t),
                                                 bc = filter.Bases(fi, 0.0);
    EXPECT_LT(std::abs((*bd)[i].rho1[0] - (*bc)[i].rho1[0]), 1e-12);
    EXPECT_LT(std::abs((*bd)[i].rho2[0] - (*bc)[i].rho2[0]), 1e-12 / 0.1);
  }
  // Continuous: the rational sum equals 1 + sum rho b on the grid (three terms: the expanded
  // polynomial of all eight would be too ill-conditioned for a tight check).
  const ResonantFilter three{{HddTerms()[0], HddTerms()[2], HddTerms()[5]}};
  EXPECT_LT(MaxRelativeError(three.Continuous().Evaluate(grid), three.Evaluate(grid)), 1e-8);
}

TEST(LeadLag, PhaseMaximumAtTheGeometricMean) {
  const LeadLagFilter lead{10.0, 90.0, 2.0};
  const double fm = std::sqrt(10.0 * 90.0);
  EXPECT_DOUBLE_EQ(lead.PrewarpHz(), fm);
  const double phi_max = std::asin((90.0 - 10.0) / (90.0 + 10.0));
  EXPECT_NEAR(std::arg(lead.Evaluate(At(fm))[0]), phi_max, 1e-14);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(20001, 1.0, 1000.0);
  Eigen::Index best;
  lead.Evaluate(grid).arg().maxCoeff(&best);
  EXPECT_NEAR(grid[best], fm, 0.5 * (grid[1] - grid[0]));
  EXPECT_NEAR(std::abs(lead.Evaluate(At(0.0))[0]), 2.0, 1e-15);  // DC gain
  // Discrete, pre-warped at sqrt(f_z f_p): the phase maximum stays exact there.
  StatusOr<BiquadCascade> d = lead.Discrete(1.0 / 1000.0);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(std::arg(d->Evaluate(At(fm))[0]), phi_max, 1e-12);
  EXPECT_EQ(d->sections[0].a2, 0.0);  // a first-order section
}

TEST(Pid, FromCrossoverGivesUnityLoopGainAndTheSeriesForm) {
  // A 5 kg mass, crossover 30 Hz: |P(j w_c)| = 1 / (m w_c^2).
  const double m = 5.0, fc = 30.0, wc = 2.0 * kPi * fc;
  StatusOr<PidController> pid = PidController::FromCrossover(fc, 1.0 / (m * wc * wc));
  ASSERT_TRUE(pid.ok()) << pid.status().ToString();
  EXPECT_TRUE(pid->Validate().ok());
  const Complex c = pid->Evaluate(At(fc))[0];
  EXPECT_NEAR(std::abs(c) / (m * wc * wc), 1.0, 1e-12);
  // Phase lead at crossover of k (1 + w_i/s)(1 + s/w_d)/(1 + s/w_lp): atan 3 - atan 1/3 - atan
  // 1/10.
  EXPECT_NEAR(std::arg(c), std::atan(3.0) - std::atan(1.0 / 3.0) - std::atan(0.1), 1e-12);
  // The parallel form equals the series form on a grid.
  const double wd = wc / 3.0, wl = wc * 3.0, wi = wc / 10.0;
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(200, 0.5, 900.0);
  const Eigen::ArrayXcd h = pid->Evaluate(grid);
  const double k =
      std::abs(c) / std::abs((1.0 + wi / Complex(0, wc)) * (1.0 + Complex(0, wc) / wd) /
                             (1.0 + Complex(0, wc) / wl));
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    const Complex s(0.0, 2.0 * kPi * grid[i]);
    const Complex series = k * (1.0 + wi / s) * (1.0 + s / wd) / (1.0 + s / wl);
    ASSERT_LT(std::abs(h[i] - series) / std::abs(series), 1e-12) << grid[i];
  }
  // Discrete at 4 kHz pre-warped at the crossover: the same loop gain there.
  StatusOr<BiquadCascade> d = pid->Discrete(1.0 / 4000.0);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(std::abs(d->Evaluate(At(fc))[0] - c) / std::abs(c), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(d->sections[0].a1 + d->sections[0].a2, -1.0);  // integrator: a pole at z = 1
}

TEST(Pid, ProportionalDerivativeWithLowPass) {
  const PidController pd{.kp = 2000.0, .ki = 0.0, .kd = 40.0, .derivative_lowpass_hz = 60.0};
  const double wl = 2.0 * kPi * 60.0;
  for (double f : {0.0, 3.0, 60.0, 700.0}) {
    const Complex s(0.0, 2.0 * kPi * f);
    const Complex expected = 2000.0 + 40.0 * s / (1.0 + s / wl);
    EXPECT_LT(std::abs(pd.Evaluate(At(f))[0] - expected) / std::abs(expected), 1e-13) << f;
  }
  StatusOr<BiquadCascade> d = pd.Discrete(1.0 / 128.0);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(d->Evaluate(At(0.0))[0].real(), 2000.0, 1e-10);
  EXPECT_EQ(d->sections[0].a2, 0.0);
}

TEST(LowPass, CutoffsAreExactAfterPrewarping) {
  const LowPass1Filter lp1{300.0};
  StatusOr<BiquadCascade> d1 = lp1.Discrete(1.0 / 2000.0);
  ASSERT_TRUE(d1.ok());
  EXPECT_NEAR(std::abs(lp1.Evaluate(At(300.0))[0]), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(std::abs(d1->Evaluate(At(300.0))[0]), std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(std::abs(d1->Evaluate(At(1000.0))[0]), 0.0, 1e-14);  // Tustin: a zero at Nyquist
  const LowPass2Filter lp2{300.0, 0.25};
  StatusOr<BiquadCascade> d2 = lp2.Discrete(1.0 / 2000.0);
  ASSERT_TRUE(d2.ok());
  EXPECT_NEAR(std::abs(lp2.Evaluate(At(300.0))[0]), 1.0 / (2.0 * 0.25), 1e-13);
  EXPECT_NEAR(std::abs(d2->Evaluate(At(300.0))[0]), 1.0 / (2.0 * 0.25), 1e-12);
}

TEST(FilterProto, ThreeForms) {
  const NotchFilter notch = NotchFilter::AtFrequency(120.0, 0.02, 0.4);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(50, 10.0, 1000.0);
  StatusOr<v1::Filter> continuous = ToFilterProto(notch, grid, 0.0);
  ASSERT_TRUE(continuous.ok()) << continuous.status().ToString();
  EXPECT_EQ(continuous->continuous().family(), "notch");
  EXPECT_EQ(continuous->continuous().parameters().at("zeta_den"), 0.4);
  EXPECT_EQ(continuous->continuous().den_size(), 3);
  EXPECT_FALSE(continuous->has_discrete());
  EXPECT_EQ(continuous->frf().freq_hz_size(), 50);
  EXPECT_EQ(continuous->frf().sample_time_s(), 0.0);
  const Complex h7 = notch.Evaluate(At(grid[7]))[0];
  EXPECT_EQ(continuous->frf().re(7), h7.real());
  EXPECT_EQ(continuous->frf().im(7), h7.imag());

  StatusOr<v1::Filter> discrete = ToFilterProto(notch, grid, 1.0 / 4000.0);
  ASSERT_TRUE(discrete.ok());
  ASSERT_TRUE(discrete->has_discrete());
  EXPECT_EQ(discrete->discrete().sections_size(), 1);
  EXPECT_EQ(discrete->frf().sample_time_s(), 1.0 / 4000.0);
  StatusOr<BiquadCascade> back = FromProto(discrete->discrete());
  ASSERT_TRUE(back.ok());
  const Complex d7 = back->Evaluate(At(grid[7]))[0];
  EXPECT_EQ(discrete->frf().re(7), d7.real());

  StatusOr<v1::Filter> resonant = ToFilterProto(
      ResonantFilter{HddTerms()}, Eigen::ArrayXd::LinSpaced(20, 100.0, 25000.0), 1.0 / 50400.0);
  ASSERT_TRUE(resonant.ok()) << resonant.status().ToString();
  EXPECT_EQ(resonant->continuous().parameters().at("frequency_hz[7]"), 21000.0);
  EXPECT_EQ(resonant->discrete().sections_size(), 8);

  Eigen::ArrayXd bad = grid;
  bad[2] = bad[1];
  const Status s = ToFilterProto(notch, bad, 0.0).status();
  EXPECT_EQ(s.field(), "freq_hz[2]");
  EXPECT_NE(s.message().find("not greater than the previous"), std::string::npos);
}

// Every family rejects its bad parameters with the parameter's name.
TEST(FilterValidation, BadParametersAreNamed) {
  auto field = [](const Status& s) {
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
    return s.field();
  };
  const double nan = std::nan("");
  Status s = NotchFilter::AtFrequency(100.0, 0.01, -0.1).Validate();
  EXPECT_EQ(field(s), "zeta_den");
  EXPECT_NE(s.message().find("-0.1"), std::string::npos);
  EXPECT_EQ(field(NotchFilter::AtFrequency(nan, 0.01, 0.1).Validate()), "frequency_num_hz");
  EXPECT_EQ(field(NotchFilter::AtFrequency(100.0, -0.01, 0.1).Validate()), "zeta_num");
  EXPECT_EQ(field(NotchFilter::AtFrequency(100.0, 0.01, 0.1).Discrete(0.0).status()),
            "sample_time_s");
  s = NotchFilter::AtFrequency(3000.0, 0.01, 0.1).Discrete(1.0 / 4000.0).status();
  EXPECT_EQ(field(s), "frequency_num_hz");
  EXPECT_NE(s.message().find("Nyquist"), std::string::npos);

  EXPECT_EQ(field(PeakFilter{6.5, -0.01, 0.001}.Validate()), "rho");
  EXPECT_EQ(field(PeakFilter{6.5, 0.01, nan}.Validate()), "eta");
  EXPECT_EQ(field(PeakFilter::AffineBases(0.0, At(1.0), 0.0).status()), "frequency_hz");
  EXPECT_EQ(field(PeakFilter::AffineBases(6.5, At(1.0), -1.0).status()), "sample_time_s");
  EXPECT_EQ(field(PeakFilter::AffineBases(6.5, At(nan), 0.0).status()), "freq_hz[0]");

  ResonantFilter resonant{HddTerms()};
  resonant.terms[1].zeta = 0.0;
  EXPECT_EQ(field(resonant.Validate()), "terms[1].zeta");
  resonant = ResonantFilter{HddTerms()};
  resonant.terms[3].rho2 = INFINITY;
  EXPECT_EQ(field(resonant.Discrete(1.0 / 50400.0).status()), "terms[3].rho2");
  resonant = ResonantFilter{HddTerms()};
  EXPECT_EQ(field(resonant.Discrete(1.0 / 40000.0).status()), "terms[7].frequency_hz");
  EXPECT_EQ(field(resonant.Bases(At(1.0), 1.0 / 40000.0).status()), "terms[7].frequency_hz");

  EXPECT_EQ(field(LeadLagFilter{0.0, 90.0, 1.0}.Validate()), "zero_hz");
  EXPECT_EQ(field(LeadLagFilter{10.0, 90.0, 0.0}.Validate()), "gain");
  EXPECT_EQ(field(LeadLagFilter{10.0, 900.0, 1.0}.Discrete(1e-3).status()), "pole_hz");

  EXPECT_EQ(field(PidController{.kp = -1.0}.Validate()), "kp");
  EXPECT_EQ(field(PidController{}.Validate()), "kp");  // all zero
  EXPECT_EQ(field(PidController{.kp = 1.0, .kd = 0.1}.Validate()), "derivative_lowpass_hz");
  EXPECT_EQ(field(PidController{.kp = 1.0, .kd = 0.1, .derivative_lowpass_hz = 800.0}
                      .Discrete(1e-3)
                      .status()),
            "derivative_lowpass_hz");
  EXPECT_EQ(field(PidController::FromCrossover(30.0, 0.0).status()), "plant_gain_at_crossover");
  EXPECT_EQ(field(PidController::FromCrossover(30.0, 1.0, 3.0, 0.2).status()), "lowpass_ratio");

  EXPECT_EQ(field(LowPass1Filter{-5.0}.Validate()), "cutoff_hz");
  EXPECT_EQ(field(LowPass2Filter{50.0, 0.0}.Validate()), "zeta");
  EXPECT_EQ(field(LowPass2Filter{50.0, 0.5}.Discrete(0.01).status()), "frequency_hz");
}

}  // namespace
}  // namespace servotune::lti
