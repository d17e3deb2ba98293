// The continuous-time Lyapunov equation A^T X + X A + Q = 0 (A n x n, Q = Q^T), by Bartels and
// Stewart (CACM 15(9), 1972): the real Schur form A = U T U^T (LAPACK dgees) turns it into the
// quasi-triangular Sylvester equation T^T Y + Y T = -U^T Q U (LAPACK dtrsyl), X = U Y U^T.
// A unique solution needs lambda_i(A) + lambda_j(A) != 0 for all i, j (e.g. A stable).
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/status.h"

namespace servotune::riccati {

// kFailed when A has eigenvalues lambda_i + lambda_j = 0 to working precision (dtrsyl perturbed
// the equation). The solution is symmetrised.
StatusOr<Eigen::MatrixXd> SolveLyapunov(const Eigen::MatrixXd& a, const Eigen::MatrixXd& q);

}  // namespace servotune::riccati
