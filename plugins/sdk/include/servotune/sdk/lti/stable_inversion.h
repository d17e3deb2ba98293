// Inversion of discrete state-space models and their bounded (non-causal) response, M (2.8)-(2.17):
// the one-sample forward shift, the inverse of a system with invertible feedthrough, and the stable
// inversion of Devasia/Chen/Paden [39]: a system with poles outside the unit circle, run on a
// finite input sequence, with its stable part forward and its unstable part backward in time.
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

// (2.8)-(2.9): u[k] -> y[k+1] of a discrete model, (A, B, C A, C B) (D must be zero).
StatusOr<StateSpace> ForwardShifted(const StateSpace& discrete);

// (2.10): H^-1 = (A - B D^-1 C, B D^-1, -D^-1 C, D^-1) for square H with invertible D; the state of
// H^-1 driven by y is the state of H driven by u. Continuous or discrete, the sample time is kept.
StatusOr<StateSpace> Inverse(const StateSpace& system);

struct BoundedResponse {
  Eigen::MatrixXd output;   // outputs x K
  Eigen::MatrixXd state;    // states x K, x[k] in the coordinates of the model
  int unstable_states = 0;  // the part run backward in time (|lambda| > 1)
};

// The bounded response (2.13)-(2.17) of a discrete model to input[:, k], k = 0..K-1, with the input
// held at input[:, 0] before k = 0 and at input[:, K-1] after K-1: the stable part (|lambda| <= 1 +
// 1e-9) starts from its steady state for input[:, 0] (x_s[-inf] at rest) and runs forward, the
// unstable part starts from its steady state for input[:, K-1] (x_u[+inf]) and runs backward. A
// model with poles only inside the unit circle gives the ordinary causal response from rest.
StatusOr<BoundedResponse> SolveBounded(const StateSpace& discrete, const Eigen::MatrixXd& input);

}  // namespace servotune::lti
