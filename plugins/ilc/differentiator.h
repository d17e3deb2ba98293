// Sampled-data differentiators xi^n (M Def. 4.4 / 5.3): discrete signals Psi_n[k] = xi^n r(t) on
// the controller grid t = k T_s that stand for the n-th derivative of the continuous reference
// r(t).
//
//  - backward (M 4.12): ((1 - z^-1)/T_s)^n z^(n/2) S for even n, and
//    ((1 - z^-1)/T_s)^n (1 + z^-1)/2 z^((n+1)/2) S for odd n, on the samples r[k] = r(k T_s);
//  - multirate zero-order hold (M 4.31, Thm 4.1/5.1):
//    xi_mr^n = L_n^-1 B_nd^-1 (z^n I - A_nd) S_n [1, d/dt, ..., d^(n-1)/dt^(n-1)]^T, the inverse of
//    the n-sample lifted (4.23) ZOH-discretised (4.24) n-th order integrator: the n inputs of block
//    i take the integrator chain exactly from the state [r, r', ..., r^(n-1)](n i T_s) to the one
//    at n (i + 1) T_s (state compatibility, M 5.7).
//
// Both are non-causal (they use r ahead of k). Outside the trial the reference is at rest: before
// k = 0 it holds r[0], after k = N-1 it holds r[N-1] with zero derivatives (true for point-to-point
// moves that end inside the trial).
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/status.h"

namespace servotune::ilc {

// Samples of one output's reference: derivatives(k, m) = r^(m)(k T_s), N x orders (m = 0..).
using ReferenceSamples = Eigen::MatrixXd;

enum class Differentiator { kBackward, kMultirateZoh };

// Psi_n = xi_bd^n r (4.12), n = 0..4 (n = 0: r[k]). Uses column 0 of `reference` only.
Eigen::VectorXd BackwardDifference(const ReferenceSamples& reference, int order,
                                   double sample_time_s);

// Psi_n = xi_mr^n r (4.31), n = 0..4 (n = 0: r[k]). Needs reference.cols() >= n (r .. r^(n-1)).
StatusOr<Eigen::VectorXd> MultirateZohDifference(const ReferenceSamples& reference, int order,
                                                 double sample_time_s);

StatusOr<Eigen::VectorXd> Differentiate(Differentiator kind, const ReferenceSamples& reference,
                                        int order, double sample_time_s);

}  // namespace servotune::ilc
