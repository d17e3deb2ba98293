// The `loop_shaping` plugin's method (DESIGN.md §3.6, B = Boeren et al.): Procedure 13 on a modal
// model and McFarlane-Glover synthesis for a classical and a multivariable weighting; see
// README.md.
#pragma once

#include "servotune/sdk/plugin_support.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/loop_shaping.pb.h"

namespace servotune::loop_shaping {

// Bad input: kInvalidArgument naming the field. A design whose closed loop is not stable is still
// a result, with outcome.feasible = false and the reason in outcome.explanation.
Status Design(const v1::LoopShapingRequest& request, v1::LoopShapingResult* result,
              const plugin::Context& context = {});

}  // namespace servotune::loop_shaping
