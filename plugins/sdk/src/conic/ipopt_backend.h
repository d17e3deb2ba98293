// The Ipopt backend of conic::Solve (internal to the SDK): the conic problem through a smooth
// reformulation, for cross-checking the native method and for problems it does not cover.
#pragma once

#include "servotune/sdk/conic/solver.h"

namespace servotune::conic::internal {

void SolveWithIpopt(const Options& options, const Problem& problem, Solution* solution,
                    Summary* summary);

}  // namespace servotune::conic::internal
