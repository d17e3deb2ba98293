// The analysis plugin's method (DESIGN.md §3.5): everything an engineer reads off a measured MIMO
// loop before designing anything — per-loop SISO margins, the circle condition, interaction and
// Gershgorin bands, the RGA, characteristic loci and the generalized Nyquist test, and a static
// real decoupling. All frequencies in Hz; the FRFs may be continuous or sampled data.
#pragma once

#include "servotune/sdk/status.h"
#include "servotune/v1/analysis.pb.h"

namespace servotune::analysis {

// Validates the request (errors name the field, e.g. "controller.freq_hz[3]") and fills result.
Status Analyze(const v1::AnalysisRequest& request, v1::AnalysisResult* result);

}  // namespace servotune::analysis
