// The `analysis` plugin: the C entry point around analysis::Analyze.
#include "analysis.h"
#include "servotune/sdk/plugin_support.h"

namespace {

servotune::Status Run(const servotune::v1::AnalysisRequest& request,
                      servotune::v1::AnalysisResult* result,
                      const servotune::plugin::Context& context) {
  context.Report(0.0, 0, 0.0, "analysing");
  servotune::Status status = servotune::analysis::Analyze(request, result);
  context.Report(1.0, 1, 0.0, "done");
  return status;
}

}  // namespace

SERVOTUNE_PLUGIN("analysis", "0.1.0", servotune::v1::AnalysisRequest, servotune::v1::AnalysisResult,
                 Run)
