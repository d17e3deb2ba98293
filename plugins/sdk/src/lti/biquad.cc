#include "servotune/sdk/lti/biquad.h"

#include <cmath>
#include <numbers>

#include "lti/check.h"
#include "lti/root_groups.h"
#include "servotune/v1/common.pb.h"

namespace servotune::lti {

using internal::CheckSameSampleTime;

Status Biquad::Validate(const std::string& field) const {
  const std::pair<const char*, double> coefficients[] = {
      {"b0", b0}, {"b1", b1}, {"b2", b2}, {"a1", a1}, {"a2", a2}};
  for (const auto& [name, value] : coefficients)
    if (Status s = internal::CheckFinite(internal::Join(field, name), value); !s.ok()) return s;
  return {};
}

bool Biquad::Stable() const { return std::abs(a2) < 1.0 && std::abs(a1) < 1.0 + a2; }

Eigen::ArrayXcd Biquad::Evaluate(const Eigen::ArrayXd& freq_hz, double sample_time_s) const {
  Eigen::ArrayXcd h(freq_hz.size());
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k)
    h[k] = AtZInverse(std::polar(1.0, -2.0 * std::numbers::pi * freq_hz[k] * sample_time_s));
  return h;
}

Status BiquadCascade::Validate(const std::string& field) const {
  if (Status s = internal::CheckSampleTime(internal::Join(field, "sample_time_s"), sample_time_s);
      !s.ok())
    return s;
  if (Status s = internal::CheckFinite(internal::Join(field, "gain"), gain); !s.ok()) return s;
  for (size_t i = 0; i < sections.size(); ++i)
    if (Status s =
            sections[i].Validate(internal::Join(field, "sections[" + std::to_string(i) + "]"));
        !s.ok())
      return s;
  return {};
}

bool BiquadCascade::Stable() const {
  for (const Biquad& b : sections)
    if (!b.Stable()) return false;
  return true;
}

Eigen::ArrayXcd BiquadCascade::Evaluate(const Eigen::ArrayXd& freq_hz) const {
  Eigen::ArrayXcd h(freq_hz.size());
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    const Complex q = std::polar(1.0, -2.0 * std::numbers::pi * freq_hz[k] * sample_time_s);
    Complex v = gain;
    for (const Biquad& b : sections) v *= b.AtZInverse(q);
    h[k] = v;
  }
  return h;
}

DiscreteTf BiquadCascade::ToDiscreteTf() const {
  DiscreteTf tf;
  tf.num = Eigen::VectorXd::Constant(1, gain);
  tf.den = Eigen::VectorXd::Ones(1);
  tf.sample_time_s = sample_time_s;
  for (const Biquad& b : sections) {
    tf.num = PolyMultiply(tf.num, Eigen::Vector3d(b.b0, b.b1, b.b2));
    tf.den = PolyMultiply(tf.den, Eigen::Vector3d(1.0, b.a1, b.a2));
  }
  return tf;
}

Eigen::VectorXd BiquadCascade::Filter(const Eigen::VectorXd& x) const {
  CascadeFilterState state(*this);
  Eigen::VectorXd y(x.size());
  for (Eigen::Index n = 0; n < x.size(); ++n) y[n] = state.Step(x[n]);
  return y;
}

StatusOr<BiquadCascade> Series(const BiquadCascade& a, const BiquadCascade& b) {
  if (Status s = CheckSameSampleTime(a.sample_time_s, b.sample_time_s); !s.ok()) return s;
  BiquadCascade r = a;
  r.gain *= b.gain;
  r.sections.insert(r.sections.end(), b.sections.begin(), b.sections.end());
  return r;
}

namespace {

// p without its trailing (highest power of z^-1) exact zeros; at least one coefficient kept.
Eigen::VectorXd TrimTrailingZeros(const Eigen::VectorXd& p) {
  Eigen::Index n = p.size();
  while (n > 1 && p[n - 1] == 0.0) --n;
  return p.head(n);
}

}  // namespace

StatusOr<BiquadCascade> ToBiquadCascade(const DiscreteTf& tf) {
  if (Status s = tf.Validate("tf"); !s.ok()) return s;
  BiquadCascade cascade;
  cascade.sample_time_s = tf.sample_time_s;
  const Eigen::VectorXd num = TrimTrailingZeros(tf.num), den = TrimTrailingZeros(tf.den);
  Eigen::Index delay = 0;
  while (delay < num.size() && num[delay] == 0.0) ++delay;
  if (delay == num.size()) {  // the zero filter
    cascade.gain = 0.0;
    return cascade;
  }
  // H = (b_d / a_0) q^d prod (1 - zeta_i q) / prod (1 - p_j q), q = z^-1, whose z-roots are the
  // roots of [b_d .. b_n] and [a_0 .. a_N] read in descending powers of z. In z:
  // H = (b_d / a_0) z^(N - m - d) prod (z - zeta_i) / prod (z - p_j), the power of z as extra
  // zeros (or poles) at the origin; the delay d is the remaining degree difference.
  const Eigen::VectorXcd zeta = PolyRoots(num.tail(num.size() - delay));
  const Eigen::VectorXcd poles = PolyRoots(den);
  const Eigen::Index m = zeta.size(), n = poles.size();
  const Eigen::Index origin = n - m - delay;
  Eigen::VectorXcd zeros_z = Eigen::VectorXcd::Zero(m + std::max<Eigen::Index>(origin, 0));
  zeros_z.head(m) = zeta;
  Eigen::VectorXcd poles_z = Eigen::VectorXcd::Zero(n + std::max<Eigen::Index>(-origin, 0));
  poles_z.head(n) = poles;
  cascade.gain = num[delay] / den[0];
  for (const internal::SectionPair& s : internal::PairSections(zeros_z, poles_z))
    cascade.sections.push_back(internal::SectionFromZ(s.numerator, s.denominator));
  return cascade;
}

CascadeFilterState::CascadeFilterState(BiquadCascade filter)
    : filter_(std::move(filter)),
      s1_(filter_.sections.size(), 0.0),
      s2_(filter_.sections.size(), 0.0) {}

double CascadeFilterState::Step(double x) {
  double v = filter_.gain * x;
  for (size_t i = 0; i < filter_.sections.size(); ++i) {
    const Biquad& b = filter_.sections[i];
    const double y = b.b0 * v + s1_[i];
    s1_[i] = b.b1 * v - b.a1 * y + s2_[i];
    s2_[i] = b.b2 * v - b.a2 * y;
    v = y;
  }
  return v;
}

void CascadeFilterState::Reset() {
  std::fill(s1_.begin(), s1_.end(), 0.0);
  std::fill(s2_.begin(), s2_.end(), 0.0);
}

void ToProto(const BiquadCascade& filter, v1::DiscreteFilter* proto) {
  proto->Clear();
  proto->set_sample_time_s(filter.sample_time_s);
  proto->set_gain(filter.gain);
  for (const Biquad& b : filter.sections) {
    v1::Biquad* s = proto->add_sections();
    s->set_b0(b.b0);
    s->set_b1(b.b1);
    s->set_b2(b.b2);
    s->set_a1(b.a1);
    s->set_a2(b.a2);
  }
}

StatusOr<BiquadCascade> FromProto(const v1::DiscreteFilter& proto) {
  BiquadCascade filter;
  filter.sample_time_s = proto.sample_time_s();
  filter.gain = proto.gain();
  for (const v1::Biquad& s : proto.sections())
    filter.sections.push_back({s.b0(), s.b1(), s.b2(), s.a1(), s.a2()});
  if (Status s = filter.Validate(""); !s.ok()) return s;
  return filter;
}

}  // namespace servotune::lti
