// TEMPORARY placeholder until the Ipopt backend lands; replaced by its real implementation.
#include "conic/ipopt_backend.h"

namespace servotune::conic::internal {

void SolveWithIpopt(const Options&, const Problem& problem, Solution*, Summary* summary) {
  summary->backend = Backend::kIpopt;
  summary->termination = Termination::kNumericalFailure;
  summary->message = "the Ipopt backend is not built yet";
  summary->num_variables = problem.num_variables();
}

}  // namespace servotune::conic::internal
