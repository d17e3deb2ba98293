#include "servotune/sdk/lti/transfer_function.h"

#include <cmath>
#include <numbers>

#include "lti/check.h"

namespace servotune::lti {

using internal::CheckSameSampleTime;

namespace {

Status CheckCoefficients(const std::string& field, const Eigen::VectorXd& c) {
  if (c.size() == 0) return InvalidArgument(field, "is empty");
  for (Eigen::Index i = 0; i < c.size(); ++i)
    if (!std::isfinite(c[i]))
      return InvalidArgument(field + "[" + std::to_string(i) + "]",
                             Number(c[i]) + " is not finite");
  return {};
}

}  // namespace

ContinuousTf ContinuousTf::Gain(double k) {
  ContinuousTf tf;
  tf.num = Eigen::VectorXd::Constant(1, k);
  return tf;
}

Status ContinuousTf::Validate(const std::string& field) const {
  if (Status s = CheckCoefficients(internal::Join(field, "num"), num); !s.ok()) return s;
  if (Status s = CheckCoefficients(internal::Join(field, "den"), den); !s.ok()) return s;
  if (den[0] == 0.0)
    return InvalidArgument(internal::Join(field, "den[0]"),
                           "the leading coefficient is zero (trim it)");
  return {};
}

bool ContinuousTf::proper() const { return PolyTrimLeadingZeros(num).size() <= den.size(); }

Complex ContinuousTf::At(Complex s) const {
  const Eigen::Index m = num.size() - 1, n = den.size() - 1;
  if (std::abs(s) <= 1.0) return PolyEvaluate(num, s) / PolyEvaluate(den, s);
  // For |s| > 1: H(s) = s^(m-n) num_rev(1/s) / den_rev(1/s), the ratio of two well-scaled sums;
  // evaluating num(s) and den(s) separately would overflow for high orders at high frequency.
  const Complex w = 1.0 / s;
  Complex a = num[m], b = den[n];
  for (Eigen::Index i = m - 1; i >= 0; --i) a = a * w + num[i];
  for (Eigen::Index i = n - 1; i >= 0; --i) b = b * w + den[i];
  Complex ratio = a / b;
  const Complex step = m >= n ? s : w;
  for (Eigen::Index i = 0; i < std::abs(m - n); ++i) ratio *= step;
  return ratio;
}

Eigen::ArrayXcd ContinuousTf::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  Eigen::ArrayXcd h(freq_hz.size());
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k)
    h[k] = At(Complex(0.0, 2.0 * std::numbers::pi * freq_hz[k]));
  return h;
}

ContinuousTf operator*(const ContinuousTf& a, const ContinuousTf& b) {
  ContinuousTf r;
  r.num = PolyMultiply(a.num, b.num);
  r.den = PolyMultiply(a.den, b.den);
  return r;
}

ContinuousTf operator+(const ContinuousTf& a, const ContinuousTf& b) {
  ContinuousTf r;
  r.num = PolyAdd(PolyMultiply(a.num, b.den), PolyMultiply(b.num, a.den));
  r.den = PolyMultiply(a.den, b.den);
  return r;
}

Status DiscreteTf::Validate(const std::string& field) const {
  if (Status s = internal::CheckSampleTime(internal::Join(field, "sample_time_s"), sample_time_s);
      !s.ok())
    return s;
  if (Status s = CheckCoefficients(internal::Join(field, "num"), num); !s.ok()) return s;
  if (Status s = CheckCoefficients(internal::Join(field, "den"), den); !s.ok()) return s;
  if (den[0] == 0.0)
    return InvalidArgument(internal::Join(field, "den[0]"), "a0 is zero: the filter is not causal");
  return {};
}

Eigen::ArrayXcd DiscreteTf::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  Eigen::ArrayXcd h(freq_hz.size());
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    // Horner in q = z^-1 (|q| = 1 on the unit circle), from the highest power of q down.
    const Complex q = std::polar(1.0, -2.0 * std::numbers::pi * freq_hz[k] * sample_time_s);
    Complex a = num[num.size() - 1], b = den[den.size() - 1];
    for (Eigen::Index i = num.size() - 2; i >= 0; --i) a = a * q + num[i];
    for (Eigen::Index i = den.size() - 2; i >= 0; --i) b = b * q + den[i];
    h[k] = a / b;
  }
  return h;
}

StatusOr<DiscreteTf> Series(const DiscreteTf& a, const DiscreteTf& b) {
  if (Status s = CheckSameSampleTime(a.sample_time_s, b.sample_time_s); !s.ok()) return s;
  DiscreteTf r;
  r.num = PolyMultiply(a.num, b.num);  // convolution is the same in either power order
  r.den = PolyMultiply(a.den, b.den);
  r.sample_time_s = a.sample_time_s;
  return r;
}

}  // namespace servotune::lti
