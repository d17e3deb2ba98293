// The LoopShapingResult from the evaluated designs: the directions of Procedure 13, both designs in
// the loadable forms, and the DesignOutcome (feasible, explanation, report, solver summary, the
// headline metrics classical -> multivariable).
#pragma once

#include "design.h"
#include "directionality.h"
#include "request.h"
#include "servotune/v1/loop_shaping.pb.h"

namespace servotune::loop_shaping {

void FillResult(const DesignInputs& inputs, const Directionality& directions,
                const DesignEvaluation& classical, const DesignEvaluation& multivariable,
                v1::LoopShapingResult* result);

// The text the CLI prints (DesignOutcome.report).
std::string Report(const DesignInputs& inputs, const Directionality& directions,
                   const DesignEvaluation& classical, const DesignEvaluation& multivariable);

}  // namespace servotune::loop_shaping
