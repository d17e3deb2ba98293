// The continuous-time models of a multirate_ff request (DESIGN.md §3.7): the modal form of the ILC
// plant files (M 2.61-2.67), a state space or a SISO transfer function, all as one strictly proper
// square lti::StateSpace; for the modal form, which states belong to which mode.
#pragma once

#include <string>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/multirate_ff.pb.h"

namespace servotune::multirate_ff {

struct Model {
  lti::StateSpace continuous;  // x' = A x + B u, y = C x, D = 0
  bool modal = false;          // states 2i, 2i+1 are mode i's [q_i, q_i'] (2.66)
  int modes = 0;

  int states() const { return continuous.states(); }
  int inputs() const { return continuous.inputs(); }
  // The state indices of the given modes, in order (2.70)-(2.71).
  std::vector<int> ModeStates(const std::vector<int>& modes) const;
};

// Exactly one of modes / state_space / transfer_function; errors name `field` and below.
StatusOr<Model> ReadModel(const v1::MultirateFfModel& model, const std::string& field);

// The largest damped frequency |Im lambda(A)| of the model [rad/s] (0 for a model of rigid modes).
double FastestMode(const lti::StateSpace& continuous);

}  // namespace servotune::multirate_ff
