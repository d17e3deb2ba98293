// A feedforward law applied and judged in continuous time:
//  - GenerateFeedforward: u[k] on the trial from the desired state at the frame instants (the
//    law's FIR) and the bounded response of its filter (M 2.13-2.17);
//  - Evaluate: the plant driven by u through a zero-order hold from rest, exactly between samples,
//    e(t) = r(t) - y(t) on the grid delta / fine_steps (M 2.5: delta / 20), its RMS and maximum;
//  - PerformanceGain: |E_r(j w)| (2.102), the steady-state RMS of e(t) for r(t) = sin(w t) over
//    RMS(r), computed exactly as the periodic steady state of the sampled-data loop.
#pragma once

#include <Eigen/Dense>
#include <limits>
#include <vector>

#include "feedforward_law.h"
#include "reference.h"
#include "servotune/sdk/lti/desired_state.h"
#include "servotune/sdk/status.h"

namespace servotune::multirate_ff {

struct GeneratedFeedforward {
  Eigen::MatrixXd u;       // inputs x K
  Eigen::MatrixXd frames;  // x^(i N delta), i = 0 .. ceil(K / N) (states x ..)
};

StatusOr<GeneratedFeedforward> GenerateFeedforward(const FeedforwardLaw& law,
                                                   const lti::DesiredState& desired, int samples,
                                                   double delta);

struct Evaluation {
  std::vector<double> rms, max, rms_on_sample;  // per output
  Eigen::MatrixXd error;                        // outputs x (fine_steps K)
  double state_tracking_error = std::numeric_limits<double>::quiet_NaN();
};

// `law` and `frames` given (the design model): also the state-tracking error at the frames,
// max_i |P (x(i N delta) - x^(i N delta))|_inf / max_i |P x^|_inf.
StatusOr<Evaluation> Evaluate(const lti::StateSpace& plant, const Eigen::MatrixXd& u,
                              const Reference& reference, double delta, int fine_steps,
                              const FeedforwardLaw* law = nullptr,
                              const Eigen::MatrixXd* frames = nullptr);

// outputs x frequencies: column f, row o is |E_r| for the reference on output o alone (the RMS of
// the error vector over the RMS of that reference); NaN where the plant has a pole at e^(j w T_f).
Eigen::MatrixXd PerformanceGain(const FeedforwardLaw& law, const lti::DesiredState& desired,
                                const lti::StateSpace& plant, double delta, int fine_steps,
                                const std::vector<double>& freq_hz);

}  // namespace servotune::multirate_ff
