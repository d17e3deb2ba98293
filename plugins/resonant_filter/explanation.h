// The resonant_filter plugin's explanation of a design that did not end well: what the CCP engine
// says failed and what to relax.
#pragma once

#include <string>

#include "servotune/sdk/ccp/ccp.h"

namespace servotune::resonant_filter {

// Empty when the design is feasible and the CCP ended normally (converged, at its iteration limit
// or with its trust region collapsed at an accepted point).
std::string Explain(const ccp::Summary& summary);

}  // namespace servotune::resonant_filter
