// The real Schur form M = U T U^T (U orthogonal, T quasi upper triangular: 1x1 blocks for real
// eigenvalues, 2x2 blocks for complex pairs) with the eigenvalues of a chosen region ordered first,
// so the first `selected` columns of U span the invariant subspace of those eigenvalues. LAPACK
// dgees with an eigenvalue selector (Anderson et al., LAPACK Users' Guide, 3rd ed., 1999, §2.4.8).
// This is the step the Riccati solvers rest on (Laub, "A Schur method for solving algebraic Riccati
// equations", IEEE TAC 24(6), 1979).
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/status.h"

namespace servotune::riccati {

enum class SchurRegion {
  kOpenLeftHalfPlane,  // Re(lambda) < 0: the stable eigenvalues of a continuous-time matrix
  kInsideUnitCircle,   // |lambda| < 1: the stable eigenvalues of a discrete-time matrix
};

struct OrderedSchur {
  Eigen::MatrixXd t;             // quasi upper triangular, the selected eigenvalues leading
  Eigen::MatrixXd u;             // orthogonal Schur vectors: M = U T U^T
  Eigen::VectorXcd eigenvalues;  // in the order of the diagonal of T
  int selected = 0;              // how many eigenvalues lie in the region (lead T and U)
};

// M square and finite. Fails (kFailed) when the QR algorithm does not converge or when reordering
// changed which eigenvalues satisfy the selector (an eigenvalue on the region's boundary to
// working precision: LAPACK's info = n + 2).
StatusOr<OrderedSchur> OrderedRealSchur(const Eigen::MatrixXd& m, SchurRegion region);

}  // namespace servotune::riccati
