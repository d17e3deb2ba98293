// The peak_filter result (peak_filter.proto): each axis' design with its margins before and after
// and its filter in the three forms, the MIMO evaluation with every filter, the report the CLI
// prints, and the DesignOutcome (feasible, explanation, solver totals, metrics).
#pragma once

#include <vector>

#include "design_state.h"
#include "request.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/peak_filter.pb.h"

namespace servotune::peak_filter {

// Fills *result (total_time_s measured from `start`).
Status AssembleResult(const v1::PeakFilterRequest& request, const StageData& stage,
                      const Settings& settings, const mimo::MarginCircle& circle,
                      const std::vector<AxisWork>& work, const WithFilters& with,
                      Clock::time_point start, v1::PeakFilterResult* result);

}  // namespace servotune::peak_filter
