// The resonant_filter plugin's method (DESIGN.md §3.2, Mae thesis ch. 6, eqs. 6.4-6.15): multiple
// resonant filters for the two actuators of a dual-stage HDD, designed on FRF data of several plant
// cases by the CCP engine (ccp/ccp.h) with frequency-grid screening.
//
// All FRFs are discrete-time responses at z = exp(j 2 pi f T_s), f in Hz; the filters are evaluated
// as implemented (each term Tustin pre-warped at its own w_i = 2 pi f_i [rad/s] at T_s).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/plugin_support.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune::resonant_filter {

// Validates the request (errors name the field, e.g. "cases[3].g_vcm.re[17]"), designs F_p and F_v
// and fills result. A design that stops without a feasible point sets result->outcome().feasible()
// = false with an explanation and returns Ok. `context` reports progress per CCP iteration and is
// polled for cancellation.
Status Design(const v1::ResonantFilterRequest& request, v1::ResonantFilterResult* result,
              const plugin::Context& context = plugin::Context());

// The `count` largest local maxima of `magnitude` over the grid that are at least min_spacing_hz
// apart (greedy, largest first; the grid's end points are not candidates), in decreasing order of
// magnitude. Fewer when the data have fewer.
std::vector<double> LargestPeaksHz(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXd& magnitude,
                                   int count, double min_spacing_hz);

}  // namespace servotune::resonant_filter
