// The `mode_shape` plugin: the C entry point around mode_shape::Design.
#include "mode_shape.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::ModeShapeRequest& request,
                      servotune::v1::ModeShapeResult* result,
                      const servotune::plugin::Context& context) {
  return servotune::mode_shape::Design(request, result, context);
}

}  // namespace

SERVOTUNE_PLUGIN("mode_shape", "0.1.0", servotune::v1::ModeShapeRequest,
                 servotune::v1::ModeShapeResult, Run)
