// Plain lifted norm-optimal ILC (M 1.12-1.13, DESIGN.md §3.4): the whole feedforward signal is
// learnt, f_{j+1} = Q (f_j + L e_j), from the criterion (5.29) with u_ff = f:
//
//   f_{j+1} = argmin |e_j - J (f - f_j)|_We^2 + |f|_Wff^2 + |f - f_j|_Wdff^2
//           = M^-1 ((J'W_e J + W_dff) f_j + J'W_e e_j),   M = J'W_e J + W_ff + W_dff,
//
// with J the lifted N x N process sensitivity of the update model (lower-triangular Toeplitz in
// the Markov parameters h of SG_i). The model is diagonal, so M is one matrix per axis; h is cut
// where |h| stays below band_tolerance * max|h|, which makes J'J banded with bandwidth b, and M is
// factorised by CHOLMOD (sparse Cholesky, natural ordering: a band needs no reordering). J f and
// J'e are applied exactly by simulation. SG of a ZOH-sampled plant has h[0] = 0 (one sample of
// delay), so J'J is singular: every axis needs W_ff + W_dff > 0.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "basis_update.h"
#include "process_sensitivity.h"
#include "servotune/sdk/nlp/solver.h"
#include "servotune/sdk/status.h"

namespace servotune::ilc {

struct LiftedUpdate {
  Eigen::MatrixXd feedforward;      // f_{j+1}, n_u x N
  Eigen::MatrixXd predicted_error;  // e_j - J (f_{j+1} - f_j), n_y x N
  // The lifted form of (5.38): sigma_max(M^-1 W_dff) = max_i W_dff,i / lambda_min(M_i).
  double convergence_value = 0.0;
  std::vector<int> bandwidth;  // per axis, samples
  bool constrained = false;    // an axis hit its actuator limit: its update is the box QP
  nlp::Summary summary;        // of the (first unusable, else last) constrained axis
};

struct LiftedOptions {
  // |f_i[k]| <= max_abs_input[i]; empty: none. Where the closed form breaks a limit, that axis
  // solves min 1/2 f'M f - r'f subject to the box by Ipopt (Hessian: M's band).
  Eigen::VectorXd max_abs_input;
  nlp::Options solver;
};

// band_tolerance when the request gives none: entries of J'J outside the band are below ~1e-8 of
// its diagonal, far below measurement noise, and the band (and the N b^2 factor) stays small.
inline constexpr double kDefaultBandTolerance = 1e-8;

// Longest impulse response accepted as "banded" (the factor costs N b^2).
inline constexpr int kMaxLiftedBandwidth = 4096;

StatusOr<LiftedUpdate> UpdateLifted(const std::vector<ProcessSensitivity>& model,
                                    const Weights& weights, const Eigen::MatrixXd& feedforward_j,
                                    const Eigen::MatrixXd& error_j, double band_tolerance,
                                    const LiftedOptions& options = {});

}  // namespace servotune::ilc
