// Connections of state-space models, with the semantics of MATLAB's series / parallel / feedback /
// append, and a diagonal state scaling that balances a realisation before numerical work on it.
// The models of one connection share their sample time; a model without states (a static gain)
// takes the other's.
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

// y = K u as a model without states.
StateSpace StaticGain(const Eigen::MatrixXd& k, double sample_time_s = 0.0);

// u -> first -> second -> y: the product second * first (first.outputs == second.inputs). The
// states are [x_first; x_second].
StatusOr<StateSpace> Series(const StateSpace& first, const StateSpace& second);

// a + b (same inputs and outputs); states [x_a; x_b].
StatusOr<StateSpace> Parallel(const StateSpace& a, const StateSpace& b);

// The closed loop y = forward (u + sign * feedback y): sign -1 is negative feedback. forward is
// p x m, feedback m x p; fails when I - sign D_f D_h is singular (an ill-posed algebraic loop).
// States [x_forward; x_feedback].
StatusOr<StateSpace> Feedback(const StateSpace& forward, const StateSpace& feedback, int sign = -1);

// diag(models[0], models[1], ...): inputs and outputs stacked.
StatusOr<StateSpace> Append(const std::vector<StateSpace>& models);

// A realisation whose states are scaled by powers of two, x = diag(scaling) x_balanced, so the rows
// [A B] and columns [A; C] of each state have comparable 1-norms (the Osborne iteration of LAPACK
// dgebal applied to the system matrix [A B; C 0], scaling the states only, as MATLAB's ssbal). The
// transfer function is unchanged and the scaling exact.
struct BalancedRealisation {
  StateSpace model;
  Eigen::VectorXd scaling;
};
BalancedRealisation BalanceStates(const StateSpace& model);

}  // namespace servotune::lti
