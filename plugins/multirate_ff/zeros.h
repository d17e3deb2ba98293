// The zeros of the forward-shifted discrete model G~_d = (A_d, B_d, C A_d, C B_d) (M 2.82): the
// eigenvalues of A_x = A~ - B~ D~^-1 C~ (2.83), and which of them are "intrinsic" (the images
// e^(z delta) of the continuous zeros z, N_2 of M 2.101) or come from the discretisation (the
// sampling zeros and the shift zero z = 0, N_1).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "model.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::multirate_ff {

struct DiscreteZeros {
  lti::StateSpace shifted;      // G~_d
  Eigen::MatrixXd a_cross;      // A_x (2.83)
  Eigen::VectorXcd zeros;       // eig(A_x)
  std::vector<bool> intrinsic;  // per zero

  // The index of the zero nearest to z.
  Eigen::Index Nearest(std::complex<double> z) const;
};

// Needs C B_d invertible. Each continuous zero claims the nearest unclaimed discrete zero.
StatusOr<DiscreteZeros> ComputeDiscreteZeros(const Model& model, double delta,
                                             const Eigen::VectorXcd& continuous_zeros);

}  // namespace servotune::multirate_ff
