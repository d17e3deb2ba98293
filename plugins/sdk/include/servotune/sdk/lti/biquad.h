// Discrete second-order sections (biquads) and gain-times-cascade filters, the form a controller
// implements (DESIGN.md §2). Everything here is discrete-time at sample_time_s [s]; frequency grids
// are in Hz and evaluated at z = exp(j 2 pi f T_s).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/lti/transfer_function.h"
#include "servotune/sdk/status.h"

namespace servotune::v1 {
class DiscreteFilter;
}

namespace servotune::lti {

// H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2), i.e. the difference equation
// y[n] = b0 x[n] + b1 x[n-1] + b2 x[n-2] - a1 y[n-1] - a2 y[n-2] (a0 = 1), as the proto Biquad.
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;

  Status Validate(const std::string& field = "biquad") const;
  // Both poles strictly inside the unit circle (the stability triangle |a2| < 1, |a1| < 1 + a2).
  bool Stable() const;
  // H at q = z^-1.
  Complex AtZInverse(Complex q) const {
    return (b0 + q * (b1 + q * b2)) / (1.0 + q * (a1 + q * a2));
  }
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz, double sample_time_s) const;
};

// H(z) = gain * prod_i section_i(z); no sections is the pure gain.
struct BiquadCascade {
  double gain = 1.0;
  std::vector<Biquad> sections;
  double sample_time_s = 0.0;  // T_s > 0 [s]

  Status Validate(const std::string& field = "filter") const;
  bool Stable() const;
  // H(exp(j 2 pi f T_s)) on the grid [Hz], as the product of the sections.
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
  // The same filter as one rational function in z^-1 (the product of the section polynomials).
  DiscreteTf ToDiscreteTf() const;
  // y = H x from zero initial state, by the sections in direct form II transposed.
  Eigen::VectorXd Filter(const Eigen::VectorXd& x) const;
};

// Series connection; both at the same sample time.
StatusOr<BiquadCascade> Series(const BiquadCascade& a, const BiquadCascade& b);

// A discrete transfer function as a cascade: its zeros and poles in z (leading zero coefficients of
// num are pure delays) grouped into second-order sections as in Tustin(), the ratio of the first
// non-zero coefficients as the gain. For controllers given as rational functions in z^-1.
StatusOr<BiquadCascade> ToBiquadCascade(const DiscreteTf& tf);

// A discrete single-input single-output state-space model as a cascade: the poles are the
// eigenvalues of A, the zeros those of A - B C / D, grouped and paired into sections as in
// Tustin(), the gain D = H(z = infinity). So H(z) = D prod (z - z_i) / prod (z - p_i) of a model
// with D != 0 (what the Tustin map makes of a continuous model, D_d = H(s = c)); a model with
// D = 0 is refused (kInvalidArgument naming "D"), one with B = 0 or C = 0 is the gain D.
StatusOr<BiquadCascade> ToBiquadCascade(const StateSpace& discrete_siso);

// A running filter for sample-by-sample simulation: direct form II transposed per section,
// s1 <- b1 x - a1 y + s2, s2 <- b2 x - a2 y, y = b0 x + s1, the gain applied at the input.
class CascadeFilterState {
 public:
  explicit CascadeFilterState(BiquadCascade filter);
  double Step(double x);
  void Reset();
  const BiquadCascade& filter() const { return filter_; }

 private:
  BiquadCascade filter_;
  std::vector<double> s1_, s2_;
};

// Conversion to and from the proto DiscreteFilter (servotune/v1/common.proto).
void ToProto(const BiquadCascade& filter, v1::DiscreteFilter* proto);
StatusOr<BiquadCascade> FromProto(const v1::DiscreteFilter& proto);

}  // namespace servotune::lti
