// Parameter checks shared by the lti sources: each returns InvalidArgument naming the field and the
// value, e.g. "notch.zeta_den: -0.1 is negative".
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"

namespace servotune::lti::internal {

// "prefix.name", or "name" when there is no prefix.
inline std::string Join(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

inline Status CheckFinite(const std::string& field, double v) {
  if (!std::isfinite(v)) return InvalidArgument(field, Number(v) + " is not finite");
  return {};
}

inline Status CheckPositive(const std::string& field, double v) {
  if (Status s = CheckFinite(field, v); !s.ok()) return s;
  if (!(v > 0.0)) return InvalidArgument(field, Number(v) + " is not positive");
  return {};
}

inline Status CheckNonNegative(const std::string& field, double v) {
  if (Status s = CheckFinite(field, v); !s.ok()) return s;
  if (v < 0.0) return InvalidArgument(field, Number(v) + " is negative");
  return {};
}

inline Status CheckSampleTime(const std::string& field, double sample_time_s) {
  return CheckPositive(field, sample_time_s);
}

// Two discrete factors of a series connection must share their sample time.
inline Status CheckSameSampleTime(double a_s, double b_s) {
  if (a_s != b_s) {
    return InvalidArgument("sample_time_s", "the factors have different sample times " +
                                                Number(a_s) + " and " + Number(b_s));
  }
  return {};
}

// A frequency [Hz] that a discrete realisation at T_s must represent: below Nyquist 1/(2 T_s).
inline Status CheckBelowNyquist(const std::string& field, double freq_hz, double sample_time_s) {
  const double nyquist_hz = 0.5 / sample_time_s;
  if (!(freq_hz < nyquist_hz))
    return InvalidArgument(field, Number(freq_hz) + " Hz is not below the Nyquist frequency " +
                                      Number(nyquist_hz) + " Hz of sample_time_s " +
                                      Number(sample_time_s));
  return {};
}

// Every f of an evaluation grid finite and >= 0 [Hz]; the error names "freq_hz[k]".
inline Status CheckGrid(const Eigen::ArrayXd& freq_hz) {
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k)
    if (!(std::isfinite(freq_hz[k]) && freq_hz[k] >= 0.0))
      return CheckNonNegative("freq_hz[" + std::to_string(k) + "]", freq_hz[k]);
  return {};
}

}  // namespace servotune::lti::internal
