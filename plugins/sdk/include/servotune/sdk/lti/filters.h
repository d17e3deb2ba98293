// The filter families of the plugins, each with the paper's continuous parameters (frequencies in
// Hz, dampings dimensionless), its continuous transfer function in s [rad/s] (Continuous()), and
// its discrete realisation at a sample time (Discrete(T_s)): Tustin pre-warped at the filter's own
// frequency (PrewarpHz()), as a biquad cascade. Every family has the same members:
//
//   Status Validate() const;                      errors name the parameter ("zeta_den: -0.1 ...")
//   ContinuousTf Continuous() const;              valid parameters only
//   StatusOr<BiquadCascade> Discrete(double T_s) const;  also checks T_s > 0 and f < Nyquist
//   double PrewarpHz() const;
//   Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;   continuous, at s = j 2 pi f;
//                                                                     valid parameters only
//   std::vector<std::pair<std::string, double>> Parameters() const;  for the proto ContinuousFilter
//   static constexpr const char* kFamily;
//
// ToFilterProto (filter_proto.h) turns any of them into the proto Filter of DESIGN.md §2.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/transfer_function.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

using FilterParameters = std::vector<std::pair<std::string, double>>;

// An affine response offset + p * slope over a grid, for parameters that enter linearly.
struct AffineResponse {
  Eigen::ArrayXcd offset;
  Eigen::ArrayXcd slope;
  Eigen::ArrayXcd At(double p) const { return offset + p * slope; }
};

// The notch of H (14): N(s) = (s^2 + 2 zeta_num w_num s + w_num^2) / (s^2 + 2 zeta_den w_den s +
// w_den^2). With equal frequencies |N(j w)| = zeta_num / zeta_den at w: a notch when zeta_num <
// zeta_den. Discrete: pre-warped at the numerator (notch) frequency.
struct NotchFilter {
  static constexpr const char* kFamily = "notch";
  double frequency_num_hz = 0.0;  // w_N,n / 2 pi [Hz], > 0
  double frequency_den_hz = 0.0;  // w_N,d / 2 pi [Hz], > 0
  double zeta_num = 0.0;          // zeta_N,n >= 0 (0: an infinitely deep notch)
  double zeta_den = 0.0;          // zeta_N,d > 0 (stable poles)

  static NotchFilter AtFrequency(double frequency_hz, double zeta_num, double zeta_den) {
    return {frequency_hz, frequency_hz, zeta_num, zeta_den};
  }

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const { return frequency_num_hz; }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

// The peak filter of M (7.1): F(s) = F_n(s, rho) / F_d(s, eta) = (s^2 + 2 rho w s + w^2) /
// (s^2 + 2 eta w s + w^2), a peak of height rho / eta at w when rho > eta (the thesis designs
// 0 <= beta eta <= rho <= 1, 7.22; that range is the plugin's constraint, not checked here).
// eta = 0 puts the poles on the imaginary axis (an undamped resonator, the internal model of a
// sinusoid); allowed, but its response is infinite at w.
struct PeakFilter {
  static constexpr const char* kFamily = "peak";
  double frequency_hz = 0.0;  // w / 2 pi [Hz], > 0
  double rho = 0.0;           // numerator damping, >= 0
  double eta = 0.0;           // denominator damping, >= 0

  // F_n(., rho) = offset + rho * slope and F_d(., eta) = offset + eta * slope on the grid: at
  // s = j 2 pi f when sample_time_s = 0, or as implemented by Discrete(sample_time_s) (the
  // continuous polynomials at the Tustin-equivalent frequency, so F_n / F_d is exactly the biquad's
  // response). The polynomials are affine in rho and eta (7.19-7.25 use them so).
  struct Bases {
    AffineResponse numerator;
    AffineResponse denominator;
  };
  static StatusOr<Bases> AffineBases(double frequency_hz, const Eigen::ArrayXd& freq_hz,
                                     double sample_time_s);

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const { return frequency_hz; }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

// One term of the resonant filter of DESIGN.md §3.2.
struct ResonantTerm {
  double frequency_hz = 0.0;  // w_i / 2 pi [Hz], > 0
  double zeta = 0.05;         // zeta_r > 0
  double rho1 = 0.0;          // weight of 2 zeta w s / (s^2 + 2 zeta w s + w^2)
  double rho2 = 0.0;          // weight of w^2 / (s^2 + 2 zeta w s + w^2)
};

// F(s) = 1 + sum_i (rho_i1 2 zeta_i w_i s + rho_i2 w_i^2) / (s^2 + 2 zeta_i w_i s + w_i^2)
// (DESIGN.md §3.2), linear in rho: rho = 0 gives F = 1, and at s = j w_i the term is
// rho_i1 - j rho_i2 / (2 zeta_i), so the two weights set gain and phase there. Discrete: each term
// Tustin pre-warped at its own w_i and the sum realised as one biquad per term (zeros from the
// parallel realisation).
struct ResonantFilter {
  static constexpr const char* kFamily = "resonant";
  std::vector<ResonantTerm> terms;

  // The two basis responses of each term on the grid, F = 1 + sum_i rho_i1 b1_i + rho_i2 b2_i:
  // continuous when sample_time_s = 0, otherwise as implemented by Discrete(sample_time_s) (each
  // term at its Tustin-equivalent frequency). The rho of the terms are ignored.
  struct Basis {
    Eigen::ArrayXcd rho1;  // 2 zeta w s / (s^2 + 2 zeta w s + w^2)
    Eigen::ArrayXcd rho2;  // w^2 / (s^2 + 2 zeta w s + w^2)
  };
  StatusOr<std::vector<Basis>> Bases(const Eigen::ArrayXd& freq_hz, double sample_time_s) const;

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  // The lowest term frequency (each term is discretised at its own; see Discrete()).
  double PrewarpHz() const;
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;  // "frequency_hz[i]", "zeta[i]", "rho1[i]", "rho2[i]"
};

// Lead/lag: F(s) = gain (1 + s / w_z) / (1 + s / w_p), DC gain `gain`. Lead for f_z < f_p: the
// phase has its maximum asin((f_p - f_z) / (f_p + f_z)) at sqrt(f_z f_p), where it is pre-warped.
struct LeadLagFilter {
  static constexpr const char* kFamily = "lead_lag";
  double zero_hz = 0.0;  // > 0
  double pole_hz = 0.0;  // > 0
  double gain = 1.0;     // finite, non-zero

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const;
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

// PID with a first-order low-pass on the derivative (parallel form):
// C(s) = kp + ki / s + kd s / (1 + s / w_lp). ki = 0 drops the integrator, kd = 0 the derivative
// (and its low-pass). Discrete: pre-warped at prewarp_hz (0: none; FromCrossover sets the
// crossover).
struct PidController {
  static constexpr const char* kFamily = "pid";
  double kp = 0.0;                     // >= 0
  double ki = 0.0;                     // >= 0 [1/s]
  double kd = 0.0;                     // >= 0 [s]
  double derivative_lowpass_hz = 0.0;  // w_lp / 2 pi [Hz]; > 0 when kd > 0
  double prewarp_hz = 0.0;             // >= 0

  // The loop-shaping PID for a crossover f_c [Hz] of a plant with |P(j 2 pi f_c)| =
  // plant_gain_at_crossover: in series form k (1 + w_i / s)(1 + s / w_d) / (1 + s / w_lp) with
  // f_d = f_c / derivative_ratio, f_lp = f_c * lowpass_ratio, f_i = f_c / integrator_ratio
  // (integrator_ratio = 0: no integrator), k such that |C P| = 1 at f_c; returned in parallel form.
  static StatusOr<PidController> FromCrossover(double crossover_hz, double plant_gain_at_crossover,
                                               double derivative_ratio = 3.0,
                                               double lowpass_ratio = 3.0,
                                               double integrator_ratio = 10.0);

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const { return prewarp_hz; }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

// First-order low-pass F(s) = w_c / (s + w_c), -3 dB at cutoff_hz, pre-warped there.
struct LowPass1Filter {
  static constexpr const char* kFamily = "low_pass_1";
  double cutoff_hz = 0.0;  // > 0

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const { return cutoff_hz; }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

// Second-order low-pass F(s) = w^2 / (s^2 + 2 zeta w s + w^2), pre-warped at frequency_hz.
struct LowPass2Filter {
  static constexpr const char* kFamily = "low_pass_2";
  double frequency_hz = 0.0;         // > 0
  double zeta = 0.7071067811865476;  // > 0

  Status Validate() const;
  ContinuousTf Continuous() const;
  StatusOr<BiquadCascade> Discrete(double sample_time_s) const;
  double PrewarpHz() const { return frequency_hz; }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  FilterParameters Parameters() const;
};

}  // namespace servotune::lti
