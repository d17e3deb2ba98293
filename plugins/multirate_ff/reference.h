// The reference r(t) of a multirate_ff request: per output the sum of its degree-7 moves and
// polynomial segments (lti::PiecewisePolynomial), zero and at rest at t = 0, evaluated on
// [0, trial_length_s).
#pragma once

#include <string>
#include <vector>

#include "servotune/sdk/lti/trajectory.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/multirate_ff.pb.h"

namespace servotune::multirate_ff {

struct Reference {
  std::vector<lti::PiecewisePolynomial> outputs;
  double trial_length_s = 0.0;
};

// Validates moves and segments (every piece inside [0, trial_length_s], r(0) = 0 at rest).
StatusOr<Reference> ReadReference(const v1::MultirateFfReference& reference, int outputs);

// The desired state needs r_i continuous with its first relative_degree_i - 1 derivatives; a jump
// of one of them at a breakpoint is bad input naming the reference.
Status CheckSmoothness(const Reference& reference, const std::vector<int>& relative_degrees);

}  // namespace servotune::multirate_ff
