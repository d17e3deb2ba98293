// The resonant_filter result (resonant_filter.proto): the filters in the three forms, per case the
// errors, stroke and margins before and after, the CCP's log, the report the CLI prints and the
// DesignOutcome (feasible, explanation, the CCP's solver summary, metrics).
#pragma once

#include <Eigen/Dense>

#include "request.h"
#include "resonant_design.h"
#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune::resonant_filter {

// The given loops (F = 1): S d (6.11), the stroke (6.12) and y_p,max (6.13), the margins.
struct GivenLoops {
  Eigen::ArrayXXcd w;            // 1 + G_p + G_v, K x C
  Eigen::ArrayXXd error;         // |S d|
  Eigen::ArrayXXd stroke;        // |G_p d / (1 + G)|
  double stroke_limit = 0;       // y_p,max (6.13): the largest stroke of any case
  double error_scale = 0;        // the worst |S d| of any case
  Eigen::ArrayXd modulus_bound;  // r_c = min(1/|w_s|, min_k |1 + G_c|) per case
};

// Fills *result from the CCP's end point x (design_time_s measured from `start`).
Status AssembleResult(const v1::ResonantFilterRequest& request, const LoopData& data,
                      const Settings& settings, const GivenLoops& given,
                      const lti::ResonantFilter& shape, const ResonantDesign& design,
                      const Eigen::VectorXd& x, const ccp::Summary& summary,
                      Clock::time_point start, v1::ResonantFilterResult* result);

}  // namespace servotune::resonant_filter
