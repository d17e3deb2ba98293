// The response of a continuous model to a sampled input held by a zero-order hold, exact between
// samples (the ZOH discretisation at T_s / substeps, applied substeps times per held value): the
// continuous-time output on a grid finer than the controller's, as the intersample evaluations of
// M 2.5 (delta / 20) and M 4.4 need.
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

struct HeldResponse {
  Eigen::MatrixXd output;  // y(t_j), t_j = j T_s / substeps, j = 0 .. K substeps - 1 (outputs x ..)
  Eigen::MatrixXd state;   // x(k T_s), k = 0 .. K (states x (K + 1))
};

// input: inputs x K, u[k] held on [k T_s, (k+1) T_s); x0 = x(0). substeps >= 1.
StatusOr<HeldResponse> SimulateHeld(const StateSpace& continuous, const Eigen::VectorXd& x0,
                                    const Eigen::MatrixXd& input, double sample_time_s,
                                    int substeps);

}  // namespace servotune::lti
