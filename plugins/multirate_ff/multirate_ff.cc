#include "multirate_ff.h"

#include <cmath>
#include <numbers>
#include <optional>

#include "approach.h"
#include "defaults.h"
#include "evaluation.h"
#include "model.h"
#include "reference.h"
#include "result.h"
#include "servotune/sdk/lti/desired_state.h"
#include "servotune/sdk/text.h"
#include "zeros.h"

namespace servotune::multirate_ff {
namespace {

StatusOr<std::vector<double>> GainGrid(const v1::MultirateFfRequest& request, double delta) {
  std::vector<double> grid;
  if (request.skip_gain()) return grid;
  if (request.gain_freq_hz().empty()) {
    // 40 points log-spaced over [0.01, 0.97] / delta: to beyond Nyquist, short of 1 / delta, where
    // a rigid body has no periodic steady state under a held input.
    const double lo = std::log(0.01 / delta), hi = std::log(0.97 / delta);
    for (int i = 0; i < 40; ++i) grid.push_back(std::exp(lo + (hi - lo) * i / 39.0));
    return grid;
  }
  for (int i = 0; i < request.gain_freq_hz_size(); ++i) {
    const double f = request.gain_freq_hz(i);
    if (!(std::isfinite(f) && f > 0.0))
      return InvalidArgument("gain_freq_hz[" + std::to_string(i) + "]",
                             Number(f) + " is not positive");
    grid.push_back(f);
  }
  return grid;
}

Status CheckNames(const v1::MultirateFfRequest& request, int outputs) {
  for (const auto& [names, field] : {std::pair{&request.output_names(), "output_names"},
                                     std::pair{&request.input_names(), "input_names"},
                                     std::pair{&request.output_units(), "output_units"},
                                     std::pair{&request.input_units(), "input_units"}}) {
    if (!names->empty() && names->size() != outputs)
      return InvalidArgument(field, std::to_string(names->size()) + " names for " +
                                        std::to_string(outputs) + " channels");
  }
  return {};
}

}  // namespace

Status Design(const v1::MultirateFfRequest& request, v1::MultirateFfResult* result) {
  result->Clear();
  const double delta = request.sample_time_s();
  if (!(std::isfinite(delta) && delta > 0.0))
    return InvalidArgument("sample_time_s", Number(delta) + " is not positive");
  auto model = ReadModel(request.model(), "model");
  if (!model.ok()) return model.status();
  std::optional<Model> true_model;
  if (request.has_true_model()) {
    auto read = ReadModel(request.true_model(), "true_model");
    if (!read.ok()) return read.status();
    if (read->inputs() != model->inputs())
      return InvalidArgument("true_model", std::to_string(read->inputs()) +
                                               " inputs, the model has " +
                                               std::to_string(model->inputs()));
    true_model = *std::move(read);
  }
  const int outputs = model->inputs();
  if (Status s = CheckNames(request, outputs); !s.ok()) return s;
  // The held input must resolve every mode of the design model (Nyquist of delta).
  const double fastest = FastestMode(model->continuous);
  if (fastest >= std::numbers::pi / delta)
    return InvalidArgument("sample_time_s", Number(delta) + " s puts the model's mode at " +
                                                Format("%.6g", fastest / (2 * std::numbers::pi)) +
                                                " Hz above the Nyquist frequency " +
                                                Format("%.6g", 0.5 / delta) +
                                                " Hz; the model allows sample_time_s < " +
                                                Format("%.6g", std::numbers::pi / fastest) + " s");
  auto reference = ReadReference(request.reference(), outputs);
  if (!reference.ok()) return reference.status();
  auto desired = lti::DesiredState::Create(model->continuous, reference->outputs);
  if (!desired.ok()) return desired.status();
  if (Status s = CheckSmoothness(*reference, desired->normal_form().relative_degrees); !s.ok())
    return s;
  const int fine_steps = static_cast<int>(OrDefault(request.fine_steps(), kDefaults.fine_steps));
  if (fine_steps > 1000)
    return InvalidArgument("fine_steps", std::to_string(fine_steps) + " is above 1000");
  auto gain_grid = GainGrid(request, delta);
  if (!gain_grid.ok()) return gain_grid.status();
  const int samples = static_cast<int>(std::ceil(reference->trial_length_s / delta - 1e-9));

  const Eigen::VectorXcd continuous_zeros = desired->normal_form().Zeros();
  std::optional<DiscreteZeros> zeros;
  if (auto z = ComputeDiscreteZeros(*model, delta, continuous_zeros); z.ok()) zeros = *z;
  auto approaches = ReadApproaches(request.approaches(), *model);
  if (!approaches.ok()) return approaches.status();
  if (approaches->empty())
    *approaches = DefaultApproaches(*model, zeros ? &*zeros : nullptr, delta);

  ResultWriter writer(request, *model, true_model ? &*true_model : nullptr, samples, fine_steps,
                      *gain_grid, result);
  writer.Zeros(continuous_zeros, zeros ? &*zeros : nullptr);
  {
    // The plant starts at rest: the desired state must be at rest at t = 0 (unstable zeros make
    // it anticipate the move).
    const Eigen::MatrixXd x0 = desired->At({0.0, reference->trial_length_s});
    const double scale = desired->At({0.5 * reference->trial_length_s}).cwiseAbs().maxCoeff();
    if (x0.col(0).cwiseAbs().maxCoeff() > 1e-9 * std::max(scale, 1e-300))
      writer.Warn(
          "the desired state is not at rest at t = 0 (the unstable zeros anticipate the "
          "move, M 2.36): the plant starts at rest, so start the move later");
  }
  for (const Approach& approach : *approaches) {
    auto built = BuildLaw(approach, *model, delta, zeros ? &*zeros : nullptr);
    if (!built.ok()) return built.status();
    auto generated = GenerateFeedforward(built->law, *desired, samples, delta);
    if (!generated.ok()) return generated.status();
    auto on_design = Evaluate(model->continuous, generated->u, *reference, delta, fine_steps,
                              &built->law, &generated->frames);
    if (!on_design.ok()) return on_design.status();
    std::optional<Evaluation> on_true;
    if (true_model) {
      auto e = Evaluate(true_model->continuous, generated->u, *reference, delta, fine_steps);
      if (!e.ok()) return e.status();
      on_true = *std::move(e);
    }
    Eigen::MatrixXd gain_design, gain_true;
    if (!gain_grid->empty()) {
      gain_design =
          PerformanceGain(built->law, *desired, model->continuous, delta, fine_steps, *gain_grid);
      if (true_model)
        gain_true = PerformanceGain(built->law, *desired, true_model->continuous, delta, fine_steps,
                                    *gain_grid);
    }
    // Every admissible set of multiplicities, simulated too (M Table 3.1).
    std::vector<std::vector<double>> candidate_rms(built->candidates.size());
    for (size_t c = 0; c < built->candidates.size(); ++c) {
      if (!built->candidates[c].admissible) continue;
      Approach fixed = approach;
      fixed.multiplicities = built->candidates[c].multiplicities;
      auto law = BuildLaw(fixed, *model, delta, nullptr);
      if (!law.ok()) continue;
      auto u = GenerateFeedforward(law->law, *desired, samples, delta);
      if (!u.ok()) continue;
      auto e = Evaluate(model->continuous, u->u, *reference, delta, fine_steps);
      if (e.ok()) candidate_rms[c] = e->rms;
    }
    writer.AddDesign(approach, *built, generated->u, *on_design, on_true ? &*on_true : nullptr,
                     gain_design, gain_true, candidate_rms);
  }
  writer.Finish();
  return {};
}

}  // namespace servotune::multirate_ff
