// Transfer functions of single-input single-output LTI systems.
//
//  - ContinuousTf: H(s) = num(s) / den(s), coefficients in DESCENDING powers of s with s in rad/s
//    (num = [b_m, ..., b_0] means b_m s^m + ... + b_0). Evaluated at s = j 2 pi f, f in Hz.
//  - DiscreteTf: H(z) = num(z^-1) / den(z^-1), coefficients in ASCENDING powers of z^-1
//    (num = [b_0, b_1, ...] means b_0 + b_1 z^-1 + ..., the difference-equation convention of the
//    biquads), with den[0] != 0, at sample_time_s. Evaluated at z = exp(j 2 pi f T_s).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>

#include "servotune/sdk/lti/polynomial.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

struct ContinuousTf {
  Eigen::VectorXd num = Eigen::VectorXd::Ones(1);  // descending powers of s [rad/s]
  Eigen::VectorXd den = Eigen::VectorXd::Ones(1);  // descending powers of s, den[0] != 0

  static ContinuousTf Gain(double k);

  // Finite coefficients, non-empty, den[0] != 0. `field` prefixes the names in the message.
  Status Validate(const std::string& field = "tf") const;

  int order() const { return static_cast<int>(den.size()) - 1; }
  // deg num <= deg den (leading zeros of num ignored).
  bool proper() const;

  Complex At(Complex s) const;
  // H(j 2 pi f) for every f of the grid [Hz]. Call Validate() first; an invalid TF gives NaN/Inf.
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
};

// Series connection a * b; parallel connection a + b.
ContinuousTf operator*(const ContinuousTf& a, const ContinuousTf& b);
ContinuousTf operator+(const ContinuousTf& a, const ContinuousTf& b);

struct DiscreteTf {
  Eigen::VectorXd num = Eigen::VectorXd::Ones(1);  // ascending powers of z^-1
  Eigen::VectorXd den = Eigen::VectorXd::Ones(1);  // ascending powers of z^-1, den[0] != 0
  double sample_time_s = 0.0;                      // T_s > 0 [s]

  Status Validate(const std::string& field = "tf") const;

  // H(exp(j 2 pi f T_s)) for every f of the grid [Hz]. Call Validate() first.
  Eigen::ArrayXcd Evaluate(const Eigen::ArrayXd& freq_hz) const;
};

// Series connection a * b; both at the same sample time.
StatusOr<DiscreteTf> Series(const DiscreteTf& a, const DiscreteTf& b);

}  // namespace servotune::lti
