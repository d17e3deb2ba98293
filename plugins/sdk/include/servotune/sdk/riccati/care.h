// The continuous-time algebraic Riccati equation (CARE)
//
//   A^T X + X A - X G X + Q = 0,   G = G^T >= 0,  Q = Q^T >= 0  (all n x n),
//
// solved for its stabilising solution X = X^T (every eigenvalue of A - G X in the open left half
// plane) by the Schur method (Laub, IEEE TAC 24(6), 1979): the Hamiltonian
//
//   H = [ A   -G  ]
//       [ -Q  -A^T]
//
// has exactly n eigenvalues in the open left half plane when (A, G) is stabilisable and (Q, A) has
// no unobservable mode on the imaginary axis; the first n ordered Schur vectors [U11; U21] of H
// span their invariant subspace and X = U21 U11^-1. For an LQ problem G = B R^-1 B^T, Q = C^T C;
// for the filter (dual) equation pass A^T, C^T S^-1 C and B B^T.
//
// As ceres::Solve: CareOptions in, the solution and a CareSummary (how it ended, the residual, the
// conditioning seen on the way, the time) out.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/status.h"

namespace servotune::riccati {

struct CareOptions {
  // Solve for X~ = X / sigma with G~ = sigma G and Q~ = Q / sigma, sigma = sqrt(||Q||_1 / ||G||_1),
  // so the two off-diagonal blocks of the Hamiltonian have equal norms (the "G" scaling of SLICOT
  // SB02RD); X is unscaled afterwards. Skipped when G or Q is zero.
  bool scale = true;
  // Newton (Kleinman) refinement of the Schur solution: X_{k+1} solves the Lyapunov equation
  // (A - G X_k)^T X + X (A - G X_k) + Q + X_k G X_k = 0, taken while the relative residual exceeds
  // refinement_tolerance and it keeps falling. 0 = the Schur solution as it is.
  int max_refinement_steps = 2;
  double refinement_tolerance = 1e-14;

  bool IsValid(std::string* error) const;
};

struct CareSummary {
  bool converged = false;
  std::string termination = "not_run";  // "converged" or "numerical_failure" / "invalid_problem"
  std::string message;
  int n = 0;
  // ||A^T X + X A - X G X + Q||_F / (||A^T X||_F + ||X A||_F + ||X G X||_F + ||Q||_F): the
  // residual relative to the size of the terms that cancel in it.
  double relative_residual = 0.0;
  double residual_before_refinement = 0.0;  // of the Schur solution
  int refinement_steps = 0;
  // ||X - X^T||_F / ||X||_F of U21 U11^-1 before it is symmetrised.
  double symmetry_error = 0.0;
  // max Re(lambda(A - G X)) [1/time unit]: negative for the stabilising solution.
  double closed_loop_abscissa = 0.0;
  // min |Re(lambda(H))| / ||H||_F: how close the Hamiltonian is to having eigenvalues on the
  // imaginary axis (where the stabilising solution stops existing).
  double hamiltonian_axis_distance = 0.0;
  // Reciprocal condition (1-norm estimate) of U11, whose inverse forms X.
  double u11_rcond = 0.0;
  double scaling = 1.0;  // sigma
  double solve_time_s = 0.0;

  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // a small table
};

// A, G, Q square, of one size, finite; G and Q symmetric (to 1e-12 relative, else kInvalidArgument
// naming "G" / "Q"). kFailed when the Hamiltonian does not have n stable eigenvalues (no
// stabilising solution: an uncontrollable or unobservable mode on the imaginary axis) or U11 is
// singular. `summary` may be null.
StatusOr<Eigen::MatrixXd> SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g,
                                    const Eigen::MatrixXd& q, const CareOptions& options = {},
                                    CareSummary* summary = nullptr);

// The relative residual of the definition above for any X (tests, and callers that transform X).
double CareRelativeResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g,
                            const Eigen::MatrixXd& q, const Eigen::MatrixXd& x);

}  // namespace servotune::riccati
