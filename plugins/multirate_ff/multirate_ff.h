// The `multirate_ff` plugin's method (DESIGN.md §3.7, M ch. 2-3): validate a MultirateFfRequest
// (errors name the field and the value), build the desired state trajectory of the design model
// (M 2.3), design every requested feedforward (M Table 2.1; MIMO multirate with the input
// multiplicities of M 3.4), and judge each in continuous time through the design model and the
// "true" model: RMS and maximum of e(t) on the grid delta / fine_steps and |E_r(j w)| (2.102).
#pragma once

#include "servotune/sdk/status.h"
#include "servotune/v1/multirate_ff.pb.h"

namespace servotune::multirate_ff {

Status Design(const v1::MultirateFfRequest& request, v1::MultirateFfResult* result);

}  // namespace servotune::multirate_ff
