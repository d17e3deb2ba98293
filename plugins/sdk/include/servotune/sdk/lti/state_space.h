// State-space models x' = A x + B u, y = C x + D u (continuous, sample_time_s = 0, time in s) or
// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] (discrete at sample_time_s > 0), their ZOH
// discretisation, the n-th order integrator chain of M (4.17)/(4.24) and the n-sample lifting
// (4.23).
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

struct StateSpace {
  Eigen::MatrixXd A, B, C, D;  // n x n, n x m, p x n, p x m
  double sample_time_s = 0.0;  // 0 = continuous-time; otherwise T_s [s]

  int states() const { return static_cast<int>(A.rows()); }
  int inputs() const { return static_cast<int>(B.cols()); }
  int outputs() const { return static_cast<int>(C.rows()); }
  bool discrete() const { return sample_time_s > 0.0; }

  // Consistent sizes, finite entries, sample_time_s >= 0 and finite.
  Status Validate(const std::string& field = "model") const;
};

// e^M by scaling and squaring with Pade approximants of degree 3, 5, 7, 9 or 13 (Higham, "The
// scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl.
// 26(4), 2005, Algorithm 2.3), chosen from the 1-norm of M. M must be square and finite.
Eigen::MatrixXd Expm(const Eigen::MatrixXd& m);

// Exact discretisation with a zero-order hold on the input: the exponential of the block matrix
// [[A, B], [0, 0]] T_s is [[A_d, B_d], [0, I]], A_d = e^(A T_s), B_d = int_0^T_s e^(A t) dt B; C
// and D unchanged. Needs a continuous model and T_s > 0. This is M (4.24) without needing A
// invertible.
StatusOr<StateSpace> ZohDiscretize(const StateSpace& continuous, double sample_time_s);

// The continuous n-th order integrator (1/s)^n in controllable canonical form, M (4.17): A_nc with
// ones on the superdiagonal, b_nc = e_n, c_nc = e_1^T, so x = [r, r', ..., r^(n-1)]. n >= 1.
StatusOr<StateSpace> IntegratorChain(int n);

// Its ZOH discretisation in closed form, M (4.24): A_nd(i, j) = T_s^(j-i) / (j-i)! for j >= i, and
// b_nd(i) = T_s^(n-i) / (n-i)! (i = 0..n-1), c_nd = e_1^T, 0.
StatusOr<StateSpace> IntegratorChainZoh(int n, double sample_time_s);

// The n-sample lifted system of a discrete model, M (4.23): A_d^n, [A_d^(n-1) B_d ... B_d], and the
// block-Toeplitz C/D with C_d A_d^i and C_d A_d^(i-j-1) B_d; its sample time is n T_s.
StatusOr<StateSpace> Lift(const StateSpace& discrete, int n);

// C (s I - A)^-1 B + D at s = j 2 pi f (continuous) or at z = exp(j 2 pi f T_s) (discrete), for
// every f of the grid [Hz], as an outputs x inputs FRF (sample_time_s copied).
StatusOr<frf::Frf> FrequencyResponse(const StateSpace& model, const Eigen::ArrayXd& freq_hz);

}  // namespace servotune::lti
