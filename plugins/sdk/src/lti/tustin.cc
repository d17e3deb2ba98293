#include "servotune/sdk/lti/tustin.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "lti/check.h"
#include "lti/root_groups.h"

namespace servotune::lti {

StatusOr<double> TustinConstant(double sample_time_s, double prewarp_hz) {
  if (Status s = internal::CheckSampleTime("sample_time_s", sample_time_s); !s.ok()) return s;
  if (Status s = internal::CheckNonNegative("prewarp_hz", prewarp_hz); !s.ok()) return s;
  if (prewarp_hz == 0.0) return 2.0 / sample_time_s;
  if (Status s = internal::CheckBelowNyquist("prewarp_hz", prewarp_hz, sample_time_s); !s.ok())
    return s;
  const double w0 = 2.0 * std::numbers::pi * prewarp_hz;
  return w0 / std::tan(0.5 * w0 * sample_time_s);
}

Eigen::ArrayXd TustinEquivalentFrequencyHz(const Eigen::ArrayXd& freq_hz, double sample_time_s,
                                           double tustin_constant) {
  return (tustin_constant / (2.0 * std::numbers::pi)) *
         (std::numbers::pi * sample_time_s * freq_hz).tan();
}

StatusOr<Biquad> TustinSection(const Eigen::Vector3d& num_s, const Eigen::Vector3d& den_s,
                               double c) {
  const bool first_order = den_s[0] == 0.0;
  if (first_order && num_s[0] != 0.0)
    return InvalidArgument("num_s[0]",
                           Number(num_s[0]) + ": the numerator degree exceeds the denominator's");
  // Substitute s = c (1 - q) / (1 + q), q = z^-1, and multiply by (1 + q)^n, n the section order:
  //   n = 2: p2 s^2 + p1 s + p0 -> (p2 c^2 + p1 c + p0) + 2 (p0 - p2 c^2) q + (p2 c^2 - p1 c + p0)
  //   q^2, n = 1: p1 s + p0 -> (p1 c + p0) + (p0 - p1 c) q.
  // (Mapping a first-order section as a second-order one would add a cancelling pole-zero pair at
  // z = -1, a marginally stable pole in the filter.)
  auto map = [c, first_order](const Eigen::Vector3d& p) {
    if (first_order) return Eigen::Vector3d(p[1] * c + p[2], p[2] - p[1] * c, 0.0);
    const double c2 = c * c;
    return Eigen::Vector3d(p[0] * c2 + p[1] * c + p[2], 2.0 * (p[2] - p[0] * c2),
                           p[0] * c2 - p[1] * c + p[2]);
  };
  const Eigen::Vector3d n = map(num_s), d = map(den_s);
  if (d[0] == 0.0 || !std::isfinite(d[0]))
    return Status(StatusCode::kFailed, "the section has a pole at s = c = " + Number(c) +
                                           " rad/s, which the Tustin map sends to z = infinity");
  return Biquad{n[0] / d[0], n[1] / d[0], n[2] / d[0], d[1] / d[0], d[2] / d[0]};
}

namespace {

Status CheckProper(const ContinuousTf& tf) {
  if (Status s = tf.Validate("tf"); !s.ok()) return s;
  if (!tf.proper())
    return InvalidArgument(
        "tf.num", "degree " + std::to_string(PolyTrimLeadingZeros(tf.num).size() - 1) +
                      " exceeds the denominator degree " + std::to_string(tf.den.size() - 1) +
                      ": an improper transfer function has no causal Tustin image");
  return {};
}

// A factor of degree 1 or 2 as the 3-vector [p2, p1, p0] in descending powers of s.
Eigen::Vector3d AsSection(const Eigen::VectorXd& factor) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  p.tail(factor.size()) = factor;
  return p;
}

}  // namespace

StatusOr<BiquadCascade> Tustin(const ContinuousTf& tf, double sample_time_s, double prewarp_hz) {
  if (Status s = CheckProper(tf); !s.ok()) return s;
  StatusOr<double> c = TustinConstant(sample_time_s, prewarp_hz);
  if (!c.ok()) return c.status();

  const Eigen::VectorXd num = PolyTrimLeadingZeros(tf.num);
  BiquadCascade cascade;
  cascade.sample_time_s = sample_time_s;
  cascade.gain = num[0] / tf.den[0];
  if (num[0] == 0.0) return cascade;  // the zero transfer function

  const std::vector<internal::SectionPair> sections =
      internal::PairSections(PolyRoots(num), PolyRoots(tf.den));
  for (const internal::SectionPair& section : sections) {
    StatusOr<Biquad> b =
        TustinSection(AsSection(section.numerator), AsSection(section.denominator), *c);
    if (!b.ok()) return b.status();
    cascade.sections.push_back(*b);
  }
  return cascade;
}

StatusOr<DiscreteTf> TustinTf(const ContinuousTf& tf, double sample_time_s, double prewarp_hz) {
  if (Status s = CheckProper(tf); !s.ok()) return s;
  StatusOr<double> c = TustinConstant(sample_time_s, prewarp_hz);
  if (!c.ok()) return c.status();
  const Eigen::Index n = tf.den.size() - 1;
  const Eigen::Vector2d one_minus_q(1.0, -1.0), one_plus_q(1.0, 1.0);  // ascending in q
  // p(s) of degree m <= n times (1 + q)^n at s = c (1 - q)/(1 + q):
  // sum_i p[i] c^(m-i) (1 - q)^(m-i) (1 + q)^(n-m+i).
  auto map = [&](const Eigen::VectorXd& p) {
    const Eigen::Index m = p.size() - 1;
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n + 1);
    for (Eigen::Index i = 0; i <= m; ++i) {
      Eigen::VectorXd term = Eigen::VectorXd::Constant(1, p[i] * std::pow(*c, double(m - i)));
      for (Eigen::Index k = 0; k < m - i; ++k) term = PolyMultiply(term, one_minus_q);
      for (Eigen::Index k = 0; k < n - m + i; ++k) term = PolyMultiply(term, one_plus_q);
      r += term;
    }
    return r;
  };
  DiscreteTf d;
  d.sample_time_s = sample_time_s;
  d.num = map(PolyTrimLeadingZeros(tf.num));
  d.den = map(tf.den);
  if (d.den[0] == 0.0)
    return Status(StatusCode::kFailed,
                  "a pole at s = c = " + Number(*c) + " rad/s is mapped to z = infinity");
  d.num /= d.den[0];
  d.den /= d.den[0];
  return d;
}

StatusOr<StateSpace> Tustin(const StateSpace& continuous, double sample_time_s, double prewarp_hz) {
  if (Status s = continuous.Validate("model"); !s.ok()) return s;
  if (continuous.discrete())
    return InvalidArgument("model.sample_time_s", "the model is already discrete");
  StatusOr<double> c = TustinConstant(sample_time_s, prewarp_hz);
  if (!c.ok()) return c.status();
  const int n = continuous.states();
  const Eigen::MatrixXd id = Eigen::MatrixXd::Identity(n, n);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(*c * id - continuous.A);
  if (n > 0 && !(lu.rcond() > 1e-14))
    return Status(StatusCode::kFailed, "c I - A is singular: a pole at s = c = " + Number(*c) +
                                           " rad/s, which the Tustin map sends to z = infinity");
  StateSpace d;
  d.sample_time_s = sample_time_s;
  const double root = std::sqrt(2.0 * (*c));
  const Eigen::MatrixXd m = lu.solve(id);  // M = (c I - A)^-1
  d.A = m * (*c * id + continuous.A);
  d.B = root * m * continuous.B;
  d.C = root * continuous.C * m;
  d.D = continuous.D + continuous.C * m * continuous.B;
  return d;
}

}  // namespace servotune::lti
