#include "servotune/sdk/lti/filter_proto.h"

#include <cmath>

#include "lti/check.h"

namespace servotune::lti {

void ToProto(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& h, double sample_time_s,
             v1::FrequencyResponse* proto) {
  proto->Clear();
  proto->set_outputs(1);
  proto->set_inputs(1);
  proto->set_sample_time_s(sample_time_s);
  proto->mutable_freq_hz()->Assign(freq_hz.data(), freq_hz.data() + freq_hz.size());
  proto->mutable_re()->Reserve(static_cast<int>(h.size()));
  proto->mutable_im()->Reserve(static_cast<int>(h.size()));
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    proto->add_re(h[k].real());
    proto->add_im(h[k].imag());
  }
}

Status AssembleFilterProto(const std::string& family, const FilterParameters& parameters,
                           const ContinuousTf& continuous, const Eigen::ArrayXcd& continuous_frf,
                           const BiquadCascade* discrete, const Eigen::ArrayXd& freq_hz,
                           v1::Filter* proto) {
  if (Status s = internal::CheckGrid(freq_hz); !s.ok()) return s;
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    if (freq_hz[k] == 0.0)
      return internal::CheckPositive("freq_hz[" + std::to_string(k) + "]", freq_hz[k]);
    if (k > 0 && !(freq_hz[k] > freq_hz[k - 1]))
      return InvalidArgument(
          "freq_hz[" + std::to_string(k) + "]",
          Number(freq_hz[k]) + " is not greater than the previous " + Number(freq_hz[k - 1]));
  }
  proto->Clear();
  v1::ContinuousFilter* c = proto->mutable_continuous();
  c->set_family(family);
  for (const auto& [name, value] : parameters) (*c->mutable_parameters())[name] = value;
  c->mutable_num()->Assign(continuous.num.data(), continuous.num.data() + continuous.num.size());
  c->mutable_den()->Assign(continuous.den.data(), continuous.den.data() + continuous.den.size());
  if (discrete == nullptr) {
    ToProto(freq_hz, continuous_frf, 0.0, proto->mutable_frf());
  } else {
    ToProto(*discrete, proto->mutable_discrete());
    proto->mutable_discrete()->set_name(family);
    ToProto(freq_hz, discrete->Evaluate(freq_hz), discrete->sample_time_s, proto->mutable_frf());
  }
  proto->mutable_frf()->set_name(family);
  return {};
}

}  // namespace servotune::lti
