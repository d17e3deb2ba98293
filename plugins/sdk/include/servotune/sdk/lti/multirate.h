// Multirate systems for state tracking (M 3.4.1, 2.2.3): the input matrix built from generalized
// controllability indices. With input multiplicities sigma_l (sum_l sigma_l = n, N = max sigma_l),
// input l is held for T_ul = (N / sigma_l) T_u and changes sigma_l times per frame T_f = N T_u
// (3.11)-(3.14); over one frame
//   x[i+1] = A x[i] + B u[i],  A = e^(A_c T_f) (3.17),  B = [B_1 .. B_m] (3.18),
//   B_l = [A_sl^(sigma_l - 1) b_sl, .., A_sl b_sl, b_sl],  A_sl = e^(A_c T_ul),
//   b_sl = int_0^T_ul e^(A_c t) dt b_cl (3.22)-(3.23),
// with u[i] = [u_1,1 .. u_1,sigma_1, u_2,1 .. u_m,sigma_m] (3.21). A square, invertible B gives the
// multirate feedforward u[i] = B^-1 (x^[i+1] - A x^[i]) (3.24)-(3.25), exact state tracking every
// frame. SISO: sigma = (n), B = [A_d^(n-1) b_d .. b_d] of the n-sample lifted ZOH model (2.21).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

struct MultirateSystem {
  std::vector<int> multiplicities;  // sigma_l per input
  int frame_samples = 0;            // N = max sigma_l
  double input_sample_time_s = 0;   // T_u
  Eigen::MatrixXd a;                // e^(A_c T_f), n x n
  Eigen::MatrixXd b;                // (3.18), n x sum sigma_l
  // hold(p, l): the entry of u[i] that input l holds at sample p of the frame (p = 0..N-1), or -1
  // for an unused input (sigma_l = 0).
  Eigen::MatrixXi hold;

  double frame_time_s() const { return frame_samples * input_sample_time_s; }
  // The (N m) x (sum sigma_l) matrix E with u[i N + p]_l = (E u[i])(p m + l): the input generation
  // of M 3.4.2 (L^-1 over the frame).
  Eigen::MatrixXd Expansion() const;
};

// Needs a continuous model, T_u > 0, one multiplicity >= 0 per input with sum sigma_l = n and each
// nonzero sigma_l dividing N (the holds then fall on the T_u grid). B may be singular (check
// SmallestSingularValue): controllability can be lost at a sample time (M footnote 1 of 3.4.1).
StatusOr<MultirateSystem> MultirateInputMatrix(const StateSpace& continuous,
                                               double input_sample_time_s,
                                               const std::vector<int>& multiplicities);

// sigma_c1(B), the smallest singular value (3.35), the figure of merit of M 3.4.3.
double SmallestSingularValue(const Eigen::MatrixXd& b);

// Every set of multiplicities sigma_l >= 0 with sum n over m inputs, in lexicographic order
// ((0, n), (1, n-1), ..., (n, 0) for m = 2), as M (3.38).
std::vector<std::vector<int>> MultiplicitySets(int order, int inputs);

}  // namespace servotune::lti
