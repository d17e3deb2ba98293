// The peak_filter plugin's explanations (M §7.4.2): what fails when an axis has no design, and
// what to relax -- a smaller filter gain, smaller margins, better decoupling.
#pragma once

#include <string>

#include "axis_design.h"
#include "request.h"

namespace servotune::peak_filter {

// What to relax when constraint family `family` ("performance (7.19)", "circle (7.20)",
// "gershgorin (7.21)") fails with a filter.
std::string Relax(const std::string& family);

// Why axis `name` has no design at alpha_min: the loop without a filter (F = 1) already failing a
// robustness family is the cause; otherwise what fails at the CCP's closest point.
std::string Explain(const std::string& name, const AxisConstraints& constraints,
                    const AxisDesign& design, const Settings& settings);

// An axis whose loop never crosses 1: the Gershgorin band [lower, upper) x f_c is undefined.
std::string ExplainNoCrossover(const std::string& name, const Settings& settings);

}  // namespace servotune::peak_filter
