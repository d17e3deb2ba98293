#include "loop_shaping.h"

#include <numbers>

#include "design.h"
#include "directionality.h"
#include "request.h"
#include "result.h"
#include "weights.h"

namespace servotune::loop_shaping {

Status Design(const v1::LoopShapingRequest& request, v1::LoopShapingResult* result,
              const plugin::Context& context) {
  StatusOr<DesignInputs> inputs = ReadRequest(request);
  if (!inputs.ok()) return inputs.status();
  const ModalPlant& plant = inputs->plant;
  // Steps 1 and 3 (Props. 9 and 11, Assumption 10).
  StatusOr<Directionality> directions =
      LocalDirectionality(plant, inputs->assumption10_max_ratio, "assumption10_max_ratio");
  if (!directions.ok()) {
    Status s = directions.status();
    return s.field() == "assumption10_max_ratio" ? InvalidArgument("modes", s.message()) : s;
  }
  // Steps 2, 6 (classical) and 4, 5 (multivariable).
  StatusOr<Weights> classical = ClassicalWeights(plant, *directions, inputs->weights);
  if (!classical.ok()) return classical.status();
  StatusOr<Weights> multivariable = MultivariableWeights(*classical, *directions, inputs->weights);
  if (!multivariable.ok()) return multivariable.status();
  context.Report(0.1, 1, 0.0, "weights");
  if (context.cancelled()) return plugin::Context::Cancelled();

  const lti::StateSpace model = plant.Realisation();
  const Mode& first = plant.flexible.front();
  const Complex resonance = std::polar(first.omega_rad_s, std::numbers::pi - std::acos(first.zeta));
  StatusOr<DesignEvaluation> a =
      SynthesizeDesign("classical", *inputs, model, *classical, resonance);
  if (!a.ok()) return a.status();
  context.Report(0.4, 2, a->ncf.gamma_min, "classical design");
  if (context.cancelled()) return plugin::Context::Cancelled();
  StatusOr<DesignEvaluation> b =
      SynthesizeDesign("multivariable", *inputs, model, *multivariable, resonance);
  if (!b.ok()) return b.status();
  context.Report(0.7, 3, b->ncf.gamma_min, "multivariable design");
  if (context.cancelled()) return plugin::Context::Cancelled();

  const Eigen::ArrayXd grid =
      inputs->freq_hz.size() > 0 ? inputs->freq_hz : DefaultGrid(*inputs, {&*a, &*b});
  StatusOr<frf::Frf> plant_frf = lti::FrequencyResponse(model, grid);
  if (!plant_frf.ok()) return plant_frf.status();
  plant_frf->output_names = inputs->output_names;
  plant_frf->input_names = inputs->input_names;
  for (DesignEvaluation* d : {&*a, &*b})
    if (Status s = EvaluateDesign(*inputs, *directions, *plant_frf, d); !s.ok()) return s;
  FillResult(*inputs, *directions, *a, *b, result);
  context.Report(1.0, 4, b->ncf.gamma_min, "done");
  return {};
}

}  // namespace servotune::loop_shaping
