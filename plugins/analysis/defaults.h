// The defaults of AnalysisRequest: what each number the request leaves 0 stands for. The one place
// they are written; analysis.proto's comments quote them, analysis.cc reads them
// (servotune/sdk/request_defaults.h). decoupling_frequency_hz 0 is not a default: it means none.
#pragma once

#include "servotune/sdk/request_defaults.h"

namespace servotune::analysis {

struct RequestDefaults {
  Default<double> circle_radius{"circle_radius", 0.5};    // |1 + lambda| >= r (H §4)
  Default<double> gain_margin_db{"gain_margin_db", 4.0};  // the circle condition (M 7.14-7.15)
  Default<double> phase_margin_deg{"phase_margin_deg", 20.0};
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::analysis
