#include "servotune/sdk/lti/filters.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "lti/check.h"
#include "lti/root_groups.h"
#include "servotune/sdk/lti/tustin.h"

namespace servotune::lti {

using internal::CheckBelowNyquist;
using internal::CheckFinite;
using internal::CheckNonNegative;
using internal::CheckPositive;

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Validates T_s and that every named frequency is below Nyquist.
Status CheckDiscrete(double sample_time_s,
                     std::initializer_list<std::pair<const char*, double>> frequencies_hz) {
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  for (const auto& [name, f] : frequencies_hz)
    if (Status s = CheckBelowNyquist(name, f, sample_time_s); !s.ok()) return s;
  return {};
}

// A single Tustin section of a transfer function of order <= 2 as a cascade.
StatusOr<BiquadCascade> SingleSection(const ContinuousTf& tf, double sample_time_s,
                                      double prewarp_hz) {
  StatusOr<double> c = TustinConstant(sample_time_s, prewarp_hz);
  if (!c.ok()) return c.status();
  BiquadCascade cascade;
  cascade.sample_time_s = sample_time_s;
  if (tf.den.size() == 1) {  // a pure gain
    cascade.gain = tf.num[tf.num.size() - 1] / tf.den[0];
    return cascade;
  }
  Eigen::Vector3d num = Eigen::Vector3d::Zero(), den = Eigen::Vector3d::Zero();
  num.tail(tf.num.size()) = tf.num;
  den.tail(tf.den.size()) = tf.den;
  StatusOr<Biquad> b = TustinSection(num, den, *c);
  if (!b.ok()) return b.status();
  cascade.sections.push_back(*b);
  return cascade;
}

ContinuousTf SecondOrder(double b2, double b1, double b0, double a2, double a1, double a0) {
  ContinuousTf tf;
  tf.num = Eigen::Vector3d(b2, b1, b0);
  tf.den = Eigen::Vector3d(a2, a1, a0);
  return tf;
}

// The angular frequency Omega [rad/s] at which to evaluate the continuous form, s = j Omega: the
// grid itself (sample_time_s = 0), or the Tustin-equivalent frequency of a realisation pre-warped
// at prewarp_hz, where the continuous form takes the discrete filter's value.
StatusOr<Eigen::ArrayXd> AngularFrequency(const Eigen::ArrayXd& freq_hz, double sample_time_s,
                                          double prewarp_hz) {
  if (Status s = internal::CheckGrid(freq_hz); !s.ok()) return s;
  if (sample_time_s == 0.0) return Eigen::ArrayXd(kTwoPi * freq_hz);
  StatusOr<double> c = TustinConstant(sample_time_s, prewarp_hz);
  if (!c.ok()) return c.status();
  return Eigen::ArrayXd(kTwoPi * TustinEquivalentFrequencyHz(freq_hz, sample_time_s, *c));
}

// re + j im as a complex array.
Eigen::ArrayXcd MakeComplex(const Eigen::ArrayXd& re, const Eigen::ArrayXd& im) {
  Eigen::ArrayXcd z(re.size());
  z.real() = re;
  z.imag() = im;
  return z;
}

}  // namespace

// ---------------------------------------------------------------------------------------- notch

Status NotchFilter::Validate() const {
  if (Status s = CheckPositive("frequency_num_hz", frequency_num_hz); !s.ok()) return s;
  if (Status s = CheckPositive("frequency_den_hz", frequency_den_hz); !s.ok()) return s;
  if (Status s = CheckNonNegative("zeta_num", zeta_num); !s.ok()) return s;
  return CheckPositive("zeta_den", zeta_den);
}

ContinuousTf NotchFilter::Continuous() const {
  const double wn = kTwoPi * frequency_num_hz, wd = kTwoPi * frequency_den_hz;
  return SecondOrder(1.0, 2.0 * zeta_num * wn, wn * wn, 1.0, 2.0 * zeta_den * wd,
                     wd * wd);  // H (14)
}

StatusOr<BiquadCascade> NotchFilter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = CheckDiscrete(sample_time_s, {{"frequency_num_hz", frequency_num_hz},
                                               {"frequency_den_hz", frequency_den_hz}});
      !s.ok())
    return s;
  return SingleSection(Continuous(), sample_time_s, PrewarpHz());
}

Eigen::ArrayXcd NotchFilter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters NotchFilter::Parameters() const {
  return {{"frequency_num_hz", frequency_num_hz},
          {"frequency_den_hz", frequency_den_hz},
          {"zeta_num", zeta_num},
          {"zeta_den", zeta_den}};
}

// ----------------------------------------------------------------------------------------- peak

StatusOr<PeakFilter::Bases> PeakFilter::AffineBases(double frequency_hz,
                                                    const Eigen::ArrayXd& freq_hz,
                                                    double sample_time_s) {
  if (Status s = CheckPositive("frequency_hz", frequency_hz); !s.ok()) return s;
  if (sample_time_s != 0.0)
    if (Status s = CheckDiscrete(sample_time_s, {{"frequency_hz", frequency_hz}}); !s.ok())
      return s;
  StatusOr<Eigen::ArrayXd> omega = AngularFrequency(freq_hz, sample_time_s, frequency_hz);
  if (!omega.ok()) return omega.status();
  const double w = kTwoPi * frequency_hz;
  // (7.1): F_n(s, rho) = (s^2 + w^2) + rho (2 w s), F_d(s, eta) = (s^2 + w^2) + eta (2 w s), at
  // s = j Omega: (w^2 - Omega^2) + rho j 2 w Omega.
  const Eigen::ArrayXd zero = Eigen::ArrayXd::Zero(freq_hz.size());
  Bases bases;
  bases.numerator.offset = MakeComplex(w * w - omega->square(), zero);
  bases.numerator.slope = MakeComplex(zero, 2.0 * w * *omega);
  bases.denominator = bases.numerator;
  return bases;
}

Status PeakFilter::Validate() const {
  if (Status s = CheckPositive("frequency_hz", frequency_hz); !s.ok()) return s;
  if (Status s = CheckNonNegative("rho", rho); !s.ok()) return s;
  return CheckNonNegative("eta", eta);
}

ContinuousTf PeakFilter::Continuous() const {
  const double w = kTwoPi * frequency_hz;
  return SecondOrder(1.0, 2.0 * rho * w, w * w, 1.0, 2.0 * eta * w, w * w);  // M (7.1)
}

StatusOr<BiquadCascade> PeakFilter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = CheckDiscrete(sample_time_s, {{"frequency_hz", frequency_hz}}); !s.ok()) return s;
  return SingleSection(Continuous(), sample_time_s, PrewarpHz());
}

Eigen::ArrayXcd PeakFilter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters PeakFilter::Parameters() const {
  return {{"frequency_hz", frequency_hz}, {"rho", rho}, {"eta", eta}};
}

// ------------------------------------------------------------------------------------ resonant

namespace {

std::string TermField(size_t i, const char* name) {
  return "terms[" + std::to_string(i) + "]." + name;
}

// The term (rho1 2 zeta w s + rho2 w^2) / (s^2 + 2 zeta w s + w^2).
ContinuousTf TermTf(const ResonantTerm& t) {
  const double w = kTwoPi * t.frequency_hz;
  ContinuousTf tf;
  tf.num = Eigen::Vector2d(t.rho1 * 2.0 * t.zeta * w, t.rho2 * w * w);
  tf.den = Eigen::Vector3d(1.0, 2.0 * t.zeta * w, w * w);
  return tf;
}

bool Active(const ResonantTerm& t) { return t.rho1 != 0.0 || t.rho2 != 0.0; }

}  // namespace

StatusOr<std::vector<ResonantFilter::Basis>> ResonantFilter::Bases(const Eigen::ArrayXd& freq_hz,
                                                                   double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = internal::CheckGrid(freq_hz); !s.ok()) return s;
  const bool discrete = sample_time_s != 0.0;
  if (discrete)
    if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  // s = j Omega with Omega = 2 pi f (continuous) or, as implemented, the Tustin-equivalent
  // Omega_i = c_i tan(pi f T_s) of each term, c_i = w_i / tan(w_i T_s / 2): the tangent is common.
  const Eigen::ArrayXd common =
      discrete ? Eigen::ArrayXd((std::numbers::pi * sample_time_s * freq_hz).tan())
               : Eigen::ArrayXd(kTwoPi * freq_hz);
  std::vector<Basis> bases;
  for (size_t i = 0; i < terms.size(); ++i) {
    const ResonantTerm& t = terms[i];
    double scale = 1.0;
    if (discrete) {
      if (Status s = CheckBelowNyquist(TermField(i, "frequency_hz"), t.frequency_hz, sample_time_s);
          !s.ok())
        return s;
      StatusOr<double> c = TustinConstant(sample_time_s, t.frequency_hz);
      if (!c.ok()) return c.status();
      scale = *c;
    }
    // At s = j Omega the common denominator is d = (w^2 - Omega^2) + j 2 zeta w Omega; in real
    // arithmetic, one pass and no temporaries: b1 = j Im(d) / d, b2 = w^2 / d.
    const double w = kTwoPi * t.frequency_hz;
    Basis basis{Eigen::ArrayXcd(freq_hz.size()), Eigen::ArrayXcd(freq_hz.size())};
    for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
      const double omega = scale * common[k];
      const double d_re = w * w - omega * omega, d_im = 2.0 * t.zeta * w * omega;
      const double inv = 1.0 / (d_re * d_re + d_im * d_im);
      basis.rho1[k] = Complex(d_im * d_im * inv, d_im * d_re * inv);
      basis.rho2[k] = Complex(w * w * d_re * inv, -w * w * d_im * inv);
    }
    bases.push_back(std::move(basis));
  }
  return bases;
}

Status ResonantFilter::Validate() const {
  for (size_t i = 0; i < terms.size(); ++i) {
    const ResonantTerm& t = terms[i];
    if (Status s = CheckPositive(TermField(i, "frequency_hz"), t.frequency_hz); !s.ok()) return s;
    if (Status s = CheckPositive(TermField(i, "zeta"), t.zeta); !s.ok()) return s;
    if (Status s = CheckFinite(TermField(i, "rho1"), t.rho1); !s.ok()) return s;
    if (Status s = CheckFinite(TermField(i, "rho2"), t.rho2); !s.ok()) return s;
  }
  return {};
}

ContinuousTf ResonantFilter::Continuous() const {
  ContinuousTf tf = ContinuousTf::Gain(1.0);
  for (const ResonantTerm& t : terms)
    if (Active(t)) tf = tf + TermTf(t);
  return tf;
}

StatusOr<BiquadCascade> ResonantFilter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  BiquadCascade cascade;
  cascade.sample_time_s = sample_time_s;
  // Each active term by Tustin pre-warped at its own w_i (terms with rho = 0 are exactly zero).
  std::vector<Biquad> parallel;
  for (size_t i = 0; i < terms.size(); ++i) {
    const ResonantTerm& t = terms[i];
    if (!Active(t)) continue;
    if (Status s = CheckBelowNyquist(TermField(i, "frequency_hz"), t.frequency_hz, sample_time_s);
        !s.ok())
      return s;
    StatusOr<double> c = TustinConstant(sample_time_s, t.frequency_hz);
    if (!c.ok()) return c.status();
    const ContinuousTf tf = TermTf(t);
    StatusOr<Biquad> b = TustinSection(Eigen::Vector3d(0.0, tf.num[0], tf.num[1]), tf.den, *c);
    if (!b.ok()) return b.status();
    parallel.push_back(*b);
  }
  if (parallel.empty()) return cascade;  // F = 1

  // F(z) = 1 + sum_i G_i(z) as the state-space sum of the terms, each G_i = b0 + (c1 z + c2) /
  // (z^2 + a1 z + a2) in controllable form. Its zeros are the eigenvalues of A - B C / D (D = F at
  // z = infinity), better conditioned than the roots of the expanded numerator polynomial.
  const Eigen::Index n = 2 * static_cast<Eigen::Index>(parallel.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  Eigen::RowVectorXd c(n);
  double d = 1.0;
  Eigen::VectorXcd poles(n);
  for (size_t i = 0; i < parallel.size(); ++i) {
    const Biquad& g = parallel[i];
    const Eigen::Index k = 2 * static_cast<Eigen::Index>(i);
    a(k, k) = -g.a1;
    a(k, k + 1) = -g.a2;
    a(k + 1, k) = 1.0;
    b[k] = 1.0;
    c[k] = g.b1 - g.b0 * g.a1;
    c[k + 1] = g.b2 - g.b0 * g.a2;
    d += g.b0;
    poles.segment(k, 2) = PolyRoots(Eigen::Vector3d(1.0, g.a1, g.a2));
  }
  if (d == 0.0)
    return Status(StatusCode::kFailed,
                  "the discrete resonant filter vanishes at z = infinity; its cascade form has "
                  "fewer zeros than poles (perturb rho)");
  Eigen::EigenSolver<Eigen::MatrixXd> eig(a - b * c / d, /*computeEigenvectors=*/false);
  cascade.gain = d;
  for (const internal::SectionPair& s : internal::PairSections(eig.eigenvalues(), poles))
    cascade.sections.push_back(internal::SectionFromZ(s.numerator, s.denominator));
  return cascade;
}

double ResonantFilter::PrewarpHz() const {
  double f = 0.0;
  for (const ResonantTerm& t : terms)
    if (f == 0.0 || t.frequency_hz < f) f = t.frequency_hz;
  return f;
}

Eigen::ArrayXcd ResonantFilter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  Eigen::ArrayXcd f = Eigen::ArrayXcd::Ones(freq_hz.size());
  StatusOr<std::vector<Basis>> bases = Bases(freq_hz, 0.0);
  if (!bases.ok()) return Eigen::ArrayXcd::Constant(freq_hz.size(), std::nan(""));
  for (size_t i = 0; i < terms.size(); ++i)
    f += terms[i].rho1 * (*bases)[i].rho1 + terms[i].rho2 * (*bases)[i].rho2;
  return f;
}

FilterParameters ResonantFilter::Parameters() const {
  FilterParameters p;
  for (size_t i = 0; i < terms.size(); ++i) {
    // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "[" + std::to_string(i).
    std::string k = "[";
    k += std::to_string(i);
    k += ']';
    p.emplace_back("frequency_hz" + k, terms[i].frequency_hz);
    p.emplace_back("zeta" + k, terms[i].zeta);
    p.emplace_back("rho1" + k, terms[i].rho1);
    p.emplace_back("rho2" + k, terms[i].rho2);
  }
  return p;
}

// ------------------------------------------------------------------------------------- lead/lag

Status LeadLagFilter::Validate() const {
  if (Status s = CheckPositive("zero_hz", zero_hz); !s.ok()) return s;
  if (Status s = CheckPositive("pole_hz", pole_hz); !s.ok()) return s;
  if (Status s = CheckFinite("gain", gain); !s.ok()) return s;
  if (gain == 0.0) return InvalidArgument("gain", "0 is not allowed (the filter would vanish)");
  return {};
}

ContinuousTf LeadLagFilter::Continuous() const {
  // gain (1 + s / w_z) / (1 + s / w_p) = gain (w_p / w_z) (s + w_z) / (s + w_p).
  const double wz = kTwoPi * zero_hz, wp = kTwoPi * pole_hz;
  ContinuousTf tf;
  tf.num = Eigen::Vector2d(gain * wp / wz, gain * wp);
  tf.den = Eigen::Vector2d(1.0, wp);
  return tf;
}

StatusOr<BiquadCascade> LeadLagFilter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = CheckDiscrete(sample_time_s, {{"zero_hz", zero_hz}, {"pole_hz", pole_hz}});
      !s.ok())
    return s;
  return SingleSection(Continuous(), sample_time_s, PrewarpHz());
}

double LeadLagFilter::PrewarpHz() const { return std::sqrt(zero_hz * pole_hz); }

Eigen::ArrayXcd LeadLagFilter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters LeadLagFilter::Parameters() const {
  return {{"zero_hz", zero_hz}, {"pole_hz", pole_hz}, {"gain", gain}};
}

// ------------------------------------------------------------------------------------------ PID

StatusOr<PidController> PidController::FromCrossover(double crossover_hz,
                                                     double plant_gain_at_crossover,
                                                     double derivative_ratio, double lowpass_ratio,
                                                     double integrator_ratio) {
  if (Status s = CheckPositive("crossover_hz", crossover_hz); !s.ok()) return s;
  if (Status s = CheckPositive("plant_gain_at_crossover", plant_gain_at_crossover); !s.ok())
    return s;
  if (Status s = CheckPositive("derivative_ratio", derivative_ratio); !s.ok()) return s;
  if (Status s = CheckPositive("lowpass_ratio", lowpass_ratio); !s.ok()) return s;
  if (Status s = CheckNonNegative("integrator_ratio", integrator_ratio); !s.ok()) return s;
  const double wc = kTwoPi * crossover_hz;
  const double wd = wc / derivative_ratio, wl = wc * lowpass_ratio;
  const double wi = integrator_ratio > 0.0 ? wc / integrator_ratio : 0.0;
  // Series form with k = 1 at s = j w_c, then k so that |C(j w_c)| |P(j w_c)| = 1.
  const Complex s(0.0, wc);
  const Complex series = (1.0 + wi / s) * (1.0 + s / wd) / (1.0 + s / wl);
  const double k = 1.0 / (plant_gain_at_crossover * std::abs(series));
  // Matching the numerators over s (1 + s / w_lp):
  //   k/w_d s^2 + k (1 + w_i/w_d) s + k w_i = (kp/w_lp + kd) s^2 + (kp + ki/w_lp) s + ki.
  PidController pid;
  pid.ki = k * wi;
  pid.kp = k * (1.0 + wi / wd) - pid.ki / wl;
  pid.kd = k / wd - pid.kp / wl;
  pid.derivative_lowpass_hz = wl / kTwoPi;
  pid.prewarp_hz = crossover_hz;
  if (pid.kd < 0.0)
    return InvalidArgument("lowpass_ratio",
                           Number(lowpass_ratio) +
                               " puts the derivative low-pass below the "
                               "derivative zero: the parallel kd would be negative");
  return pid;
}

Status PidController::Validate() const {
  if (Status s = CheckNonNegative("kp", kp); !s.ok()) return s;
  if (Status s = CheckNonNegative("ki", ki); !s.ok()) return s;
  if (Status s = CheckNonNegative("kd", kd); !s.ok()) return s;
  if (kp == 0.0 && ki == 0.0 && kd == 0.0)
    return InvalidArgument("kp", "kp, ki and kd are all zero");
  if (kd > 0.0)
    if (Status s = CheckPositive("derivative_lowpass_hz", derivative_lowpass_hz); !s.ok())
      return InvalidArgument(s.field(), s.message() + " (needed when kd > 0)");
  if (Status s = CheckNonNegative("derivative_lowpass_hz", derivative_lowpass_hz); !s.ok())
    return s;
  return CheckNonNegative("prewarp_hz", prewarp_hz);
}

ContinuousTf PidController::Continuous() const {
  const double wl = kTwoPi * derivative_lowpass_hz;
  ContinuousTf tf;
  if (ki != 0.0 && kd != 0.0) {
    // (kp + ki/s + kd s/(1 + s/w_lp)) = ((kp + kd w_lp) s^2 + (kp w_lp + ki) s + ki w_lp) /
    // (s^2 + w_lp s).
    tf.num = Eigen::Vector3d(kp + kd * wl, kp * wl + ki, ki * wl);
    tf.den = Eigen::Vector3d(1.0, wl, 0.0);
  } else if (kd != 0.0) {
    tf.num = Eigen::Vector2d(kp + kd * wl, kp * wl);
    tf.den = Eigen::Vector2d(1.0, wl);
  } else if (ki != 0.0) {
    tf.num = Eigen::Vector2d(kp, ki);
    tf.den = Eigen::Vector2d(1.0, 0.0);
  } else {
    tf = ContinuousTf::Gain(kp);
  }
  return tf;
}

StatusOr<BiquadCascade> PidController::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  if (kd > 0.0)
    if (Status s = CheckBelowNyquist("derivative_lowpass_hz", derivative_lowpass_hz, sample_time_s);
        !s.ok())
      return s;
  if (prewarp_hz > 0.0)
    if (Status s = CheckBelowNyquist("prewarp_hz", prewarp_hz, sample_time_s); !s.ok()) return s;
  return SingleSection(Continuous(), sample_time_s, prewarp_hz);
}

Eigen::ArrayXcd PidController::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters PidController::Parameters() const {
  return {{"kp", kp},
          {"ki", ki},
          {"kd", kd},
          {"derivative_lowpass_hz", derivative_lowpass_hz},
          {"prewarp_hz", prewarp_hz}};
}

// ------------------------------------------------------------------------------------ low-pass

Status LowPass1Filter::Validate() const { return CheckPositive("cutoff_hz", cutoff_hz); }

ContinuousTf LowPass1Filter::Continuous() const {
  const double w = kTwoPi * cutoff_hz;
  ContinuousTf tf;
  tf.num = Eigen::VectorXd::Constant(1, w);
  tf.den = Eigen::Vector2d(1.0, w);
  return tf;
}

StatusOr<BiquadCascade> LowPass1Filter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = CheckDiscrete(sample_time_s, {{"cutoff_hz", cutoff_hz}}); !s.ok()) return s;
  return SingleSection(Continuous(), sample_time_s, PrewarpHz());
}

Eigen::ArrayXcd LowPass1Filter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters LowPass1Filter::Parameters() const { return {{"cutoff_hz", cutoff_hz}}; }

Status LowPass2Filter::Validate() const {
  if (Status s = CheckPositive("frequency_hz", frequency_hz); !s.ok()) return s;
  return CheckPositive("zeta", zeta);
}

ContinuousTf LowPass2Filter::Continuous() const {
  const double w = kTwoPi * frequency_hz;
  ContinuousTf tf;
  tf.num = Eigen::VectorXd::Constant(1, w * w);
  tf.den = Eigen::Vector3d(1.0, 2.0 * zeta * w, w * w);
  return tf;
}

StatusOr<BiquadCascade> LowPass2Filter::Discrete(double sample_time_s) const {
  if (Status s = Validate(); !s.ok()) return s;
  if (Status s = CheckDiscrete(sample_time_s, {{"frequency_hz", frequency_hz}}); !s.ok()) return s;
  return SingleSection(Continuous(), sample_time_s, PrewarpHz());
}

Eigen::ArrayXcd LowPass2Filter::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  return Continuous().Evaluate(freq_hz);
}

FilterParameters LowPass2Filter::Parameters() const {
  return {{"frequency_hz", frequency_hz}, {"zeta", zeta}};
}

}  // namespace servotune::lti
