// The native backend on a working set of cones (Options::working_set): see working_set.cc.
#pragma once

#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic::internal {

void SolveNativeOnWorkingSet(const Options& options, const Problem& problem, Solution* solution,
                             Summary* summary);

}  // namespace servotune::conic::internal
