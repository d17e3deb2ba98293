// The example plugin, the one to copy: is the modulus margin of a SISO loop at least a bound?
// It has what every plugin has: the request validated (errors name the field), its default in one
// place, the work done by the sdk, the one DesignOutcome filled, and the C entry point exported.
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/plugin_support.h"
#include "servotune/sdk/request_defaults.h"
#include "servotune/sdk/text.h"
#include "servotune/v1/example.pb.h"

namespace servotune::example {

constexpr Default<double> kMinModulusMargin{"min_modulus_margin", 0.5};  // |S| <= 6 dB

Status Run(const v1::ExampleRequest& request, v1::ExampleResult* result, const plugin::Context&) {
  StatusOr<frf::Frf> loop = frf::FromProto(request.loop());
  if (!loop.ok()) return loop.status().WithFieldPrefix("loop");
  if (loop->outputs != 1 || loop->inputs != 1) return InvalidArgument("loop.outputs", "not 1 x 1");
  StatusOr<double> bound =
      CheckedOrDefault(request.min_modulus_margin(), kMinModulusMargin, "is not in (0, 1]",
                       [](double v) { return v > 0 && v <= 1; });
  if (!bound.ok()) return bound.status();
  StatusOr<mimo::LoopMargins> margins = mimo::SisoMargins(*loop);
  if (!margins.ok()) return margins.status().WithFieldPrefix("loop");
  mimo::ToProto(*margins, result->mutable_margins());
  const v1::Margins& m = result->margins();
  v1::DesignOutcome* outcome = result->mutable_outcome();
  outcome->set_feasible(m.modulus_margin() >= *bound);
  if (!outcome->feasible()) {
    outcome->set_explanation(
        Format("min |1 + L| is %.3f at %.4g Hz, below %.3f: retune the "
               "controller, or relax min_modulus_margin",
               m.modulus_margin(), m.modulus_margin_hz(), *bound));
  }
  outcome->set_report(Format("example: min |1 + L| = %.3f at %.4g Hz (bound %.3f)\n",
                             m.modulus_margin(), m.modulus_margin_hz(), *bound));
  AddMetric(outcome, "modulus_margin", "", kNoBefore, m.modulus_margin(), v1::Metric::HIGHER);
  return Status::Ok();
}

}  // namespace servotune::example

SERVOTUNE_PLUGIN("example", "0.1.0", servotune::v1::ExampleRequest, servotune::v1::ExampleResult,
                 servotune::example::Run)
