// The analysis plugin's method (DESIGN.md §3.5): everything an engineer reads off a measured MIMO
// loop before designing anything — per-loop SISO margins (every crossing, upper and lower gain
// margins, delay margins, as allmargin; the same per characteristic locus), the circle condition,
// interaction and Gershgorin bands, the RGA, characteristic loci and the generalized Nyquist test,
// and a static real decoupling. All frequencies in Hz; the FRFs may be continuous or sampled data.
#pragma once

#include "servotune/sdk/status.h"
#include "servotune/v1/analysis.pb.h"

namespace servotune::analysis {

// The criteria a request sets, with its zeros replaced by the defaults (defaults.h).
struct Criteria {
  double circle_radius = 0.0;     // loci: |1 + lambda| >= r (H §4: 0.5)
  double gain_margin_db = 0.0;    // circle condition (M 7.14-7.15: 4 dB)
  double phase_margin_deg = 0.0;  // (20 deg)
};
Criteria CriteriaOf(const v1::AnalysisRequest& request);

// Validates the request (errors name the field, e.g. "controller.freq_hz[3]") and fills result.
Status Analyze(const v1::AnalysisRequest& request, v1::AnalysisResult* result);

}  // namespace servotune::analysis
