// The resonant_filter plugin's explanation (explanation.h).
#include "explanation.h"

namespace servotune::resonant_filter {

std::string Explain(const ccp::Summary& summary) {
  const bool stopped_early = summary.termination != ccp::Termination::kConverged &&
                             summary.termination != ccp::Termination::kIterationLimit &&
                             summary.termination != ccp::Termination::kTrustRegionCollapsed;
  if (summary.feasible && !stopped_early) return {};
  std::string why = summary.message;
  // The given loops (F = 1) meet (6.14) by construction (the stroke limit and the modulus bounds
  // are theirs, their phase deviation is 0): what fails is a convex solve, not the constraints.
  if (summary.termination == ccp::Termination::kSubproblemFailed ||
      summary.termination == ccp::Termination::kInfeasible) {
    why +=
        "; relax: the convex steps (backend CONIC_BACKEND_IPOPT, full_grid) or a smaller "
        "trust_region";
  }
  return why;
}

}  // namespace servotune::resonant_filter
