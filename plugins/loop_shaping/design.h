// One loop-shaping design (classical or multivariable weights) from the weights to the evaluated
// closed loop: P_s = W_2 P W_1, the NCF controller K_s, C = -W_1 K_s W_2 for negative feedback, its
// Tustin form and biquads, the closed-loop poles and the targeted pole, and on a frequency grid the
// process sensitivity by direction, the four-block peak and the generalized Nyquist test.
#pragma once

#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "closed_loop.h"
#include "directionality.h"
#include "ncf_synthesis.h"
#include "request.h"
#include "servotune/sdk/lti/biquad.h"
#include "weights.h"

namespace servotune::loop_shaping {

struct EntryCascade {
  int output = 0, input = 0;
  lti::BiquadCascade cascade;
  double max_relative_error = 0.0;
};

struct DesignEvaluation {
  std::string name;
  Weights weights;
  lti::StateSpace shaped_plant, shaped_controller;  // K_s: positive feedback, as ncfsyn
  lti::StateSpace controller;                       // C = -W_1 K_s W_2: u = -C y
  std::optional<lti::StateSpace> controller_discrete;
  std::vector<EntryCascade> biquads;
  NcfSummary ncf;
  ClosedLoopPoles closed_loop;
  std::vector<Complex> band_poles;
  Complex targeted_pole;
  // On the grid.
  frf::Frf controller_frf;  // discrete when sample_time_s > 0
  SensitivityDirections sp;
  double four_block_peak = 0.0;
  mimo::NyquistResult nyquist;
  // On the measured FRF, when given.
  std::optional<SensitivityDirections> measured_sp;
  std::optional<mimo::NyquistResult> measured_nyquist;
  std::vector<std::string> warnings;
};

// The state-space part: shaped plant, synthesis, controller and its discrete forms, closed-loop
// poles and the pole the first resonance becomes.
StatusOr<DesignEvaluation> SynthesizeDesign(const std::string& name, const DesignInputs& inputs,
                                            const lti::StateSpace& plant, const Weights& weights,
                                            Complex first_resonance);

// The default grid (loop_shaping.proto's freq_hz): 600 log-spaced points merged with 21 points in
// steps of zeta f / 2 across every lightly damped (zeta < 0.03) pole of the plant, of the
// controllers and of the closed loops, so the phase of det(I + L) moves little between neighbours.
Eigen::ArrayXd DefaultGrid(const DesignInputs& inputs,
                           const std::vector<const DesignEvaluation*>& designs);

// The FRF part on `grid` (plant_frf = P on it) and on the measured FRF.
Status EvaluateDesign(const DesignInputs& inputs, const Directionality& directions,
                      const frf::Frf& plant_frf, DesignEvaluation* design);

}  // namespace servotune::loop_shaping
