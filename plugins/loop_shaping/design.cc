#include "design.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/lti/tustin.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

// The biquad cascade of every entry of the discrete controller, checked against its state space.
void EntryCascades(const DesignInputs& inputs, DesignEvaluation* d) {
  const lti::StateSpace& c = *d->controller_discrete;
  if (c.states() > inputs.max_biquad_order) {
    d->warnings.push_back(
        Format("%s: no biquads: the controller has order %d > "
               "max_biquad_order %d (use controller_discrete)",
               d->name.c_str(), c.states(), inputs.max_biquad_order));
    return;
  }
  const double nyquist = 0.5 / c.sample_time_s;
  const Eigen::ArrayXd check =
      Eigen::ArrayXd::LinSpaced(200, std::log(nyquist * 1e-4), std::log(nyquist * 0.999)).exp();
  for (int i = 0; i < c.outputs(); ++i)
    for (int j = 0; j < c.inputs(); ++j) {
      lti::StateSpace entry{c.A, c.B.col(j), c.C.row(i), c.D.block(i, j, 1, 1), c.sample_time_s};
      StatusOr<lti::BiquadCascade> cascade = lti::ToBiquadCascade(entry);
      if (!cascade.ok()) {
        d->warnings.push_back(Format("%s: entry (%d, %d) has no biquad form: %s", d->name.c_str(),
                                     i, j, cascade.status().message().c_str()));
        continue;
      }
      const Eigen::ArrayXcd h = cascade->Evaluate(check);
      const frf::Frf reference = *lti::FrequencyResponse(entry, check);
      const double error =
          ((h - reference.values.col(0)).abs() / reference.values.col(0).abs().max(1e-300))
              .maxCoeff();
      d->biquads.push_back({i, j, *cascade, error});
    }
}

void AddPoleNeighbourhood(Complex pole, double low_hz, double high_hz, std::vector<double>* grid) {
  const double f = PoleHz(pole), zeta = PoleDamping(pole);
  // Above zeta 0.03 the half-power band 2 zeta f holds 4 or more points of the log grid.
  if (!(zeta > 0.0) || zeta >= 0.03 || f <= low_hz || f >= high_hz) return;
  for (int i = -10; i <= 10; ++i) {
    const double g = f * (1.0 + zeta * 0.5 * i);  // steps of zeta f / 2 across +-5 zeta f
    if (g > low_hz && g < high_hz) grid->push_back(g);
  }
}

}  // namespace

StatusOr<DesignEvaluation> SynthesizeDesign(const std::string& name, const DesignInputs& inputs,
                                            const lti::StateSpace& plant, const Weights& weights,
                                            Complex first_resonance) {
  DesignEvaluation d;
  d.name = name;
  d.weights = weights;
  StatusOr<lti::StateSpace> pw1 = lti::Series(weights.w1, plant);  // P W_1
  if (!pw1.ok()) return pw1.status();
  StatusOr<lti::StateSpace> ps = lti::Series(*pw1, weights.w2);  // W_2 P W_1
  if (!ps.ok()) return ps.status();
  d.shaped_plant = *ps;
  StatusOr<lti::StateSpace> ks = NcfSynthesis(d.shaped_plant, inputs.ncf, &d.ncf);
  if (!ks.ok()) return Status(ks.status().code(), name + " design: " + ks.status().message());
  d.shaped_controller = *ks;
  // C = -W_1 K_s W_2: the input W_2, then K_s, then W_1, negated for u = -C y.
  StatusOr<lti::StateSpace> ksw2 = lti::Series(weights.w2, d.shaped_controller);
  if (!ksw2.ok()) return ksw2.status();
  StatusOr<lti::StateSpace> c = lti::Series(*ksw2, weights.w1);
  if (!c.ok()) return c.status();
  d.controller = *c;
  d.controller.C = -d.controller.C;
  d.controller.D = -d.controller.D;
  if (inputs.sample_time_s > 0.0) {
    StatusOr<lti::StateSpace> discrete =
        lti::Tustin(d.controller, inputs.sample_time_s, inputs.prewarp_hz);
    if (!discrete.ok()) return discrete.status();
    d.controller_discrete = *discrete;
    EntryCascades(inputs, &d);
  }
  StatusOr<ClosedLoopPoles> poles = ClosedLoopEigenvalues(plant, d.controller);
  if (!poles.ok()) return poles.status();
  d.closed_loop = *poles;
  d.band_poles = PolesInBand(d.closed_loop.poles, inputs.weights.crossover_high_hz,
                             inputs.weights.damping_band_high_hz);
  StatusOr<Complex> tracked = TrackPole(plant, d.controller, first_resonance);
  if (tracked.ok()) {
    d.targeted_pole = *tracked;
  } else {  // a reporting aid, not the design: fall back to the nearest closed-loop pole
    d.targeted_pole = d.closed_loop.poles[0];
    for (const Complex& p : d.closed_loop.poles)
      if (std::abs(p - first_resonance) < std::abs(d.targeted_pole - first_resonance))
        d.targeted_pole = p;
    d.warnings.push_back(name + ": " + tracked.status().message() +
                         "; the targeted pole is the closed-loop pole nearest the open-loop one");
  }
  return d;
}

Eigen::ArrayXd DefaultGrid(const DesignInputs& inputs,
                           const std::vector<const DesignEvaluation*>& designs) {
  const WeightOptions& w = inputs.weights;
  const double low = w.crossover_low_hz / 20.0;
  double high = std::max(20.0 * w.damping_band_high_hz, 10.0 * w.rolloff_hz);
  if (inputs.sample_time_s > 0.0) high = std::min(high, 0.999 * 0.5 / inputs.sample_time_s);
  std::vector<double> grid;
  const int count = 600;
  for (int k = 0; k < count; ++k)
    grid.push_back(low * std::pow(high / low, double(k) / (count - 1)));
  for (const Mode& m : inputs.plant.flexible)
    AddPoleNeighbourhood(std::polar(m.omega_rad_s, std::numbers::pi - std::acos(m.zeta)), low, high,
                         &grid);
  for (const DesignEvaluation* d : designs) {
    const Eigen::VectorXcd controller_poles =
        Eigen::EigenSolver<Eigen::MatrixXd>(d->controller.A, false).eigenvalues();
    for (const Complex& p : controller_poles) AddPoleNeighbourhood(p, low, high, &grid);
    for (const Complex& p : d->closed_loop.poles) AddPoleNeighbourhood(p, low, high, &grid);
  }
  std::sort(grid.begin(), grid.end());
  std::vector<double> unique;
  for (double f : grid)
    if (unique.empty() || f > unique.back() * (1.0 + 1e-9)) unique.push_back(f);
  return Eigen::Map<Eigen::ArrayXd>(unique.data(), static_cast<Eigen::Index>(unique.size()));
}

Status EvaluateDesign(const DesignInputs& inputs, const Directionality& directions,
                      const frf::Frf& plant_frf, DesignEvaluation* d) {
  const Eigen::ArrayXd& grid = plant_frf.freq_hz;
  StatusOr<frf::Frf> c = lti::FrequencyResponse(d->controller, grid);
  if (!c.ok()) return c.status();
  if (d->controller_discrete) {
    StatusOr<frf::Frf> cd = lti::FrequencyResponse(*d->controller_discrete, grid);
    if (!cd.ok()) return cd.status();
    d->controller_frf = *cd;
  } else {
    d->controller_frf = *c;
  }
  const Eigen::MatrixXd u = directions.t_y2.transpose(), v = directions.t_u2;
  StatusOr<SensitivityDirections> sp =
      ProcessSensitivityByDirection(plant_frf, *c, u, v, directions.target);
  if (!sp.ok()) return sp.status();
  d->sp = *sp;
  StatusOr<frf::Frf> ps = lti::FrequencyResponse(d->shaped_plant, grid);
  StatusOr<frf::Frf> ks = lti::FrequencyResponse(d->shaped_controller, grid);
  if (!ps.ok() || !ks.ok()) return ps.ok() ? ks.status() : ps.status();
  StatusOr<double> peak = FourBlockPeak(*ps, *ks);
  if (!peak.ok()) return peak.status();
  d->four_block_peak = *peak;
  StatusOr<mimo::NyquistResult> nyquist = NyquistOfLoop(plant_frf, *c, d->controller);
  if (!nyquist.ok()) return nyquist.status();
  d->nyquist = *nyquist;
  if (!inputs.measured) return {};
  // The controller as implemented for sampled data, as designed for continuous-time data.
  const frf::Frf& measured = *inputs.measured;
  const bool discrete = measured.sample_time_s > 0.0 && d->controller_discrete;
  const lti::StateSpace& model = discrete ? *d->controller_discrete : d->controller;
  StatusOr<frf::Frf> cm = lti::FrequencyResponse(model, measured.freq_hz);
  if (!cm.ok()) return cm.status();
  if (discrete && measured.sample_time_s != inputs.sample_time_s)
    d->warnings.push_back(
        "measured.sample_time_s differs from sample_time_s: the measured loop "
        "uses the controller discretised at sample_time_s");
  StatusOr<SensitivityDirections> msp =
      ProcessSensitivityByDirection(measured, *cm, u, v, directions.target);
  if (!msp.ok()) return msp.status().WithFieldPrefix("measured");
  d->measured_sp = *msp;
  StatusOr<mimo::NyquistResult> mn = NyquistOfLoop(measured, *cm, model);
  if (!mn.ok()) return mn.status().WithFieldPrefix("measured");
  d->measured_nyquist = *mn;
  return {};
}

}  // namespace servotune::loop_shaping
