// The peak_filter plugin's method (DESIGN.md §3.1, M ch. 7): from the FRF of a MIMO stage P, its
// fixed diagonal controller C and the scan error spectrum e (or the output disturbance d = S^-1 e,
// 7.10), one peak filter per requested axis, each designed on its own SISO loop L0 = P_ll C_l with
// the circle condition and the generalized Gershgorin bands of the MIMO plant (axis_design.h),
// then judged together: the MIMO characteristic loci of P C F and the predicted error
// e_w = S_w S^-1 e (7.29). Frequencies in Hz; P, C and e on one grid (continuous or sampled data);
// the filter continuous, or as implemented at the request's sample_time_s.
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/plugin_support.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/peak_filter.pb.h"

namespace servotune::peak_filter {

// Validates the request (errors name the field and the value, e.g. "axes[1]: 7 is not an axis of
// the 6 x 6 plant") and fills result. An axis without a feasible design is not an error: the
// result has feasible = false and says which constraint fails where and what to relax.
Status DesignPeakFilters(const v1::PeakFilterRequest& request, v1::PeakFilterResult* result,
                         const plugin::Context& context = plugin::Context());

// RMS of a spectrum read as a one-sided amplitude spectral density: sqrt(int |x(f)|^2 df) over
// the grid, trapezoidal in linear f.
double SpectrumRms(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& spectrum);

}  // namespace servotune::peak_filter
