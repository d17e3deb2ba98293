// A filter family (filters.h) as the proto Filter of DESIGN.md §2, in its three forms: continuous
// parameters with num/den in s [rad/s], the discrete biquad cascade at the controller's sample
// time, and its FRF on the request grid.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/transfer_function.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune::lti {

// A 1 x 1 FrequencyResponse proto of h on the grid (sample_time_s 0 = continuous-time data).
void ToProto(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& h, double sample_time_s,
             v1::FrequencyResponse* proto);

// Fills `proto` from the parts. discrete may be null (then `discrete` is left absent and the FRF is
// the continuous response); otherwise the FRF is the discrete filter's response, as implemented.
// The grid must be finite, positive and strictly increasing (errors name "freq_hz[k]").
Status AssembleFilterProto(const std::string& family, const FilterParameters& parameters,
                           const ContinuousTf& continuous, const Eigen::ArrayXcd& continuous_frf,
                           const BiquadCascade* discrete, const Eigen::ArrayXd& freq_hz,
                           v1::Filter* proto);

// Any family of filters.h. sample_time_s = 0: continuous form and continuous FRF only; > 0: also
// the discrete cascade (Discrete(sample_time_s)) and the FRF of that cascade.
template <typename FilterFamily>
StatusOr<v1::Filter> ToFilterProto(const FilterFamily& filter, const Eigen::ArrayXd& freq_hz,
                                   double sample_time_s) {
  if (Status s = filter.Validate(); !s.ok()) return s;
  v1::Filter proto;
  if (sample_time_s == 0.0) {
    Status s = AssembleFilterProto(FilterFamily::kFamily, filter.Parameters(), filter.Continuous(),
                                   filter.Evaluate(freq_hz), nullptr, freq_hz, &proto);
    if (!s.ok()) return s;
    return proto;
  }
  StatusOr<BiquadCascade> discrete = filter.Discrete(sample_time_s);
  if (!discrete.ok()) return discrete.status();
  Status s = AssembleFilterProto(FilterFamily::kFamily, filter.Parameters(), filter.Continuous(),
                                 filter.Evaluate(freq_hz), &*discrete, freq_hz, &proto);
  if (!s.ok()) return s;
  return proto;
}

}  // namespace servotune::lti
