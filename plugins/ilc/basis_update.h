// Norm-optimal ILC with basis functions (M 5.4): the MIMO parameterisation u_ff = Psi theta (5.33)
// with the diagonal (5.43) or full (5.44) structure, the update theta_{j+1} = Q theta_j + L e_j
// (5.34-5.36) that minimises (5.29) for the update model SG, the predicted error (5.31) and the
// monotonic-convergence value (5.38). With actuator limits the same criterion is minimised subject
// to |u_ff,i[k]| <= u_max,i by Ipopt (a convex QP).
//
// The update model is diagonal (axis i: input i -> output i), so SG Psi is block-separated by
// input: the normal matrix is assembled per axis and never forms the lifted SG.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "differentiator.h"
#include "process_sensitivity.h"
#include "servotune/sdk/nlp/solver.h"
#include "servotune/sdk/status.h"

namespace servotune::ilc {

enum class Structure { kDiagonal, kFull };

// Basis names and their derivative orders: position 0, velocity 1, acceleration 2, jerk 3, snap 4.
StatusOr<int> BasisOrder(const std::string& name);

// Where parameter p acts: u_ff,input += theta_p * psi_{output, basis}.
struct ParameterIndex {
  int input = 0;
  int output = 0;
  int basis = 0;
};

// (5.43) diagonal: theta = [theta_11, theta_22, ...]; (5.44) full: [theta_11, theta_12, ...,
// theta_21, ...], each theta_io = one value per basis in the order given.
std::vector<ParameterIndex> Parameterization(Structure structure, int axes, int bases);

// Basis functions of every output: psi[o] is N x n_basis, column b = xi^(order_b) r_o.
struct BasisFunctions {
  std::vector<Eigen::MatrixXd> psi;
  std::vector<int> orders;
  Eigen::Index samples() const { return psi.empty() ? 0 : psi[0].rows(); }
};

// reference[o]: N x orders samples of r_o and its derivatives.
StatusOr<BasisFunctions> MakeBasisFunctions(const std::vector<ReferenceSamples>& reference,
                                            const std::vector<int>& orders,
                                            Differentiator differentiator, double sample_time_s);

// u_ff = Psi theta, n_u x N.
Eigen::MatrixXd Feedforward(const std::vector<ParameterIndex>& parameters,
                            const BasisFunctions& basis, int inputs, const Eigen::VectorXd& theta);

struct Weights {
  Eigen::VectorXd error;               // W_e per output, > 0
  Eigen::VectorXd feedforward;         // W_ff per input, >= 0
  Eigen::VectorXd feedforward_change;  // W_dff per input, >= 0
  // Optional per-basis diagonals (one per basis, empty = none): the terms
  // sum_p w_b(p) |psi_p theta_p|^2 added to |u_ff|_Wff^2 and |u_ff - u_ff,j|_Wdff^2, i.e. each
  // basis's own feedforward contribution penalised (diagonal in theta, in the units of u_ff^2).
  Eigen::VectorXd feedforward_basis;
  Eigen::VectorXd feedforward_change_basis;
};

struct BasisUpdateOptions {
  Eigen::VectorXd max_abs_input;  // per input; empty: unconstrained (closed form)
  nlp::Options solver;            // for the constrained QP
};

struct BasisUpdate {
  Eigen::VectorXd theta;            // theta_{j+1}
  Eigen::MatrixXd feedforward;      // u_ff,j+1 = Psi theta_{j+1}, n_u x N
  Eigen::MatrixXd predicted_error;  // (5.31), n_y x N
  double convergence_value = 0.0;   // (5.38)
  int rank = 0;                     // of the normal matrix Psi'(SG'W_e SG + W_ff + W_dff)Psi
  bool constrained = false;
  nlp::Summary summary;  // when constrained
};

// One update from trial j: theta_j, its measured error e_j (n_y x N). Parameters that the data does
// not excite (a zero reference, rank < n_theta) keep their value (the minimum-norm update).
StatusOr<BasisUpdate> UpdateParameters(const std::vector<ParameterIndex>& parameters,
                                       const BasisFunctions& basis,
                                       const std::vector<ProcessSensitivity>& model,
                                       const Weights& weights, const Eigen::VectorXd& theta_j,
                                       const Eigen::MatrixXd& error_j,
                                       const BasisUpdateOptions& options);

}  // namespace servotune::ilc
