// The mode_shape result (mode_shape.proto): per mode its lines, angles, shape, transformation and
// notch, the conventional notches, the loci distances, the report the CLI prints and the
// DesignOutcome (feasible, explanation, the tuning's solver summary, metrics).
#pragma once

#include "design_state.h"
#include "request.h"
#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/mode_shape.pb.h"

namespace servotune::mode_shape {

// Fills *result (solve_time_s measured from `start`).
Status AssembleResult(const DesignInput& in, const ModeShapeDesign& design, Clock::time_point start,
                      v1::ModeShapeResult* result);

}  // namespace servotune::mode_shape
