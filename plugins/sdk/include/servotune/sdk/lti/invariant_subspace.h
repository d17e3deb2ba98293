// Invariant subspaces of a real square matrix for a chosen part of its spectrum, and the real
// block diagonalisation that separates two parts (the stable/unstable split of M 2.13 and 2.32,
// the pole and zero assignments of the multiplicative decomposition M 2.83).
//
// Computed from the complex Schur form A = Q T Q^H (Eigen::ComplexSchur), reordered by Givens swaps
// of adjacent diagonal entries (as LAPACK ztrexc) until the chosen eigenvalues lead: the leading
// columns of Q then span the invariant subspace, also for repeated eigenvalues and Jordan blocks.
// The chosen part must be closed under conjugation; its real basis is orthonormal.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <functional>

#include "servotune/sdk/status.h"

namespace servotune::lti {

using EigenvalueSelector = std::function<bool(std::complex<double>)>;

// An orthonormal real basis V (n x k, V^T V = I) of the A-invariant subspace that belongs to the
// eigenvalues the selector accepts (k of them with multiplicity). Fails when the accepted set is
// not closed under conjugation (then no real invariant subspace of that dimension exists).
StatusOr<Eigen::MatrixXd> InvariantSubspace(const Eigen::MatrixXd& a,
                                            const EigenvalueSelector& selected);

// A = T blkdiag(A_1, A_2) T^-1 with A_1 (k x k) carrying the accepted eigenvalues and A_2 the rest;
// T = [V_1, V_2] from the two invariant subspaces. Fails when they are not complementary (cond(T)
// above 1e12: the two parts share eigenvalues to working precision).
struct BlockDiagonalForm {
  Eigen::MatrixXd t, t_inverse;  // n x n
  Eigen::MatrixXd a1, a2;        // k x k, (n-k) x (n-k)
  int k = 0;
};
StatusOr<BlockDiagonalForm> BlockDiagonalize(const Eigen::MatrixXd& a,
                                             const EigenvalueSelector& first);

// The selectors of the stable/unstable splits, boundary included on the stable side as M (2.13)
// and (2.32) do: |lambda| <= 1 (discrete) or Re(lambda) <= 0 (continuous), within `tolerance`.
EigenvalueSelector InsideUnitCircle(double tolerance = 1e-9);
EigenvalueSelector InClosedLeftHalfPlane(double tolerance = 1e-9);

}  // namespace servotune::lti
