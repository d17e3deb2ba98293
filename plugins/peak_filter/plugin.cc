// The `peak_filter` plugin: the C entry point around peak_filter::DesignPeakFilters.
#include "peak_filter.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::PeakFilterRequest& request,
                      servotune::v1::PeakFilterResult* result,
                      const servotune::plugin::Context& context) {
  context.Report(0.0, 0, 0.0, "designing peak filters");
  return servotune::peak_filter::DesignPeakFilters(request, result, context);
}

}  // namespace

SERVOTUNE_PLUGIN("peak_filter", "0.1.0", servotune::v1::PeakFilterRequest,
                 servotune::v1::PeakFilterResult, Run)
