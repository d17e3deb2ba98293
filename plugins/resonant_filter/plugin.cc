// The `resonant_filter` plugin: the C entry point around resonant_filter::Design.
#include "resonant_filter.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::ResonantFilterRequest& request,
                      servotune::v1::ResonantFilterResult* result,
                      const servotune::plugin::Context& context) {
  context.Report(0.0, 0, 0.0, "designing resonant filters");
  servotune::Status status = servotune::resonant_filter::Design(request, result, context);
  if (status.ok())
    context.Report(1.0, result->ccp_iterations(), result->worst_error_after_m(), "done");
  return status;
}

}  // namespace

SERVOTUNE_PLUGIN("resonant_filter", "0.1.0", servotune::v1::ResonantFilterRequest,
                 servotune::v1::ResonantFilterResult, Run)
