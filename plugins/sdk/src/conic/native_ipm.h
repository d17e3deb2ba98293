// The native backend of conic::Solve (internal to the SDK): a primal-dual interior-point method on
// the homogeneous self-dual embedding of
//   minimise c'x  subject to  G x + s = h,  s in K = R_+^{m_l} x (Q^3)^{m_c},
// specialised for few variables and very many 3-dimensional cones (see native_ipm.cc for the
// method).
#pragma once

#include "servotune/sdk/conic/solver.h"

namespace servotune::conic::internal {

// Solves a validated problem (finite data, consistent sizes; conic::Solve checks both first).
void SolveNative(const Options& options, const Problem& problem, Solution* solution,
                 Summary* summary);

}  // namespace servotune::conic::internal
