// The `ilc` plugin: the C entry point around ilc::Design.
#include "ilc.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::IlcRequest& request, servotune::v1::IlcResult* result,
                      const servotune::plugin::Context& context) {
  context.Report(0.0, 0, 0.0, "ilc update");
  servotune::Status status = servotune::ilc::Design(request, result);
  context.Report(1.0, 1, result->convergence_value(), "done");
  return status;
}

}  // namespace

SERVOTUNE_PLUGIN("ilc", "0.1.0", servotune::v1::IlcRequest, servotune::v1::IlcResult, Run)
