// The `multirate_ff` plugin: the C entry point around multirate_ff::Design.
#include "multirate_ff.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::MultirateFfRequest& request,
                      servotune::v1::MultirateFfResult* result,
                      const servotune::plugin::Context& context) {
  context.Report(0.0, 0, 0.0, "multirate feedforward designs");
  servotune::Status status = servotune::multirate_ff::Design(request, result);
  context.Report(1.0, 1, 0.0, "done");
  return status;
}

}  // namespace

SERVOTUNE_PLUGIN("multirate_ff", "0.1.0", servotune::v1::MultirateFfRequest,
                 servotune::v1::MultirateFfResult, Run)
