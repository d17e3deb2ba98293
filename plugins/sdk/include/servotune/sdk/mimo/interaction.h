// Interaction index and Gershgorin bands of the Direct Nyquist Array (M 1.10-1.11, 7.16-7.17).
//
// The thesis normalises by columns: M_lm = |P_lm / P_mm| for l != m, 0 on the diagonal (7.16; 1.10
// writes the same with indices j, i). The row-normalised matrix |P_lm / P_ll| is D^-1 M D with
// D = diag|P_mm|, so its Perron root, the interaction index, is the same number either way.
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/grid_minimum.h"
#include "servotune/sdk/status.h"

namespace servotune::mimo {

// (7.16): M_lm = |P_lm / P_mm| (l != m), M_ll = 0. A zero diagonal entry is an invalid argument.
StatusOr<Eigen::MatrixXd> InteractionMatrix(const Eigen::MatrixXcd& p,
                                            const std::string& name = "matrix");

// The Perron root of a square non-negative matrix: its spectral radius, which for such a matrix
// is itself a (real, non-negative) eigenvalue (Perron-Frobenius). Computed from all eigenvalues,
// not by power iteration: a zero-diagonal M is often periodic (2 x 2 always is), where power
// iteration does not converge.
double PerronRoot(const Eigen::MatrixXd& nonnegative);

// The interaction index lambda = PerronRoot(M) (1.10, 7.16): 0 for a diagonal matrix; for a 2 x 2,
// sqrt(|p12 p21 / (p11 p22)|).
StatusOr<double> InteractionIndex(const Eigen::MatrixXcd& p, const std::string& name = "matrix");

// lambda(w_k) at every grid point of a square plant FRF.
StatusOr<Eigen::ArrayXd> InteractionIndex(const frf::Frf& plant);

// (1.11) / (7.17 with F = 1): the generalized Gershgorin band radius of loop l,
// r_l(w_k) = lambda(w_k) |P_ll(j w_k) C_ll(j w_k)|, as a K x n array. Only the diagonal of the
// controller enters (decentralised control); it must be n x n on the plant's grid.
StatusOr<Eigen::ArrayXXd> GeneralizedGershgorinRadius(const frf::Frf& plant,
                                                      const frf::Frf& controller);

// The classical Gershgorin radii of a square loop L (K x n): by rows r_i = sum_{j != i} |L_ij|, by
// columns r_i = sum_{j != i} |L_ji|. Every eigenvalue of L(j w_k) lies in the union over i of the
// discs |z - L_ii| <= r_i, for either choice.
enum class GershgorinSide { kRows, kColumns };
StatusOr<Eigen::ArrayXXd> GershgorinRadius(const frf::Frf& loop, GershgorinSide side);

// The clearance of the Gershgorin bands from -1: min over k, l of |1 + L_ll(j w_k)| - r_l(w_k),
// with loop = the diagonal loop gains (K x n, entry (k, l) = L_ll(j w_k)) and radii K x n. Positive
// means no band contains -1 (the DNA stability condition with a stable controller).
StatusOr<GridMinimum> GershgorinClearance(const Eigen::ArrayXd& freq_hz,
                                          const Eigen::ArrayXXcd& diagonal_loop,
                                          const Eigen::ArrayXXd& radius);

// The diagonal loop gains L_ll = P_ll C_ll (K x n) of a square plant and controller FRF.
StatusOr<Eigen::ArrayXXcd> DiagonalLoopGain(const frf::Frf& plant, const frf::Frf& controller);

}  // namespace servotune::mimo
