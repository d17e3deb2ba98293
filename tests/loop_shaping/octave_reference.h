// Runs Octave's ncfsyn (ncfsyn_reference.m, octave-control) once on the plugin's plant and weights
// and reads back what it computed: the independent reference of the loop_shaping test and
// benchmark. One octave-cli start per call (about a second), so callers batch every design.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::loop_shaping::testing {

struct OctaveDesignInput {
  std::string name;
  lti::StateSpace plant, w1, w2;
};

struct OctaveDesignOutput {
  double gamma_min = 0.0;       // norm(N, inf) of ncfsyn's optimal loop
  double gamma_level = 0.0;     // factor sqrt(1 + rho(X Z)) from Octave's care()
  double gamma_achieved = 0.0;  // norm(N, inf) with the factor controller
  frf::Frf controller;          // -(W1 Ks W2): negative feedback
  frf::Frf shaped_controller;   // Ks: positive feedback
  double ncfsyn_time_s = 0.0;   // median over `repeats`
  double care_time_s = 0.0;     // the two care() solves
};

// Writes <dir>/inputs.m, runs octave-cli on tests/loop_shaping/ncfsyn_reference.m, parses
// <dir>/outputs.txt. kUnavailable when octave-cli cannot be run.
StatusOr<std::vector<OctaveDesignOutput>> RunOctaveNcfsyn(
    const std::string& dir, const std::vector<OctaveDesignInput>& designs, double factor,
    const Eigen::ArrayXd& freq_hz, int repeats = 0);

}  // namespace servotune::loop_shaping::testing
