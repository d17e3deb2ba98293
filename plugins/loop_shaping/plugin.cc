// The `loop_shaping` plugin: the C entry point around loop_shaping::Design.
#include "loop_shaping.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::LoopShapingRequest& request,
                      servotune::v1::LoopShapingResult* result,
                      const servotune::plugin::Context& context) {
  return servotune::loop_shaping::Design(request, result, context);
}

}  // namespace

SERVOTUNE_PLUGIN("loop_shaping", "0.1.0", servotune::v1::LoopShapingRequest,
                 servotune::v1::LoopShapingResult, Run)
