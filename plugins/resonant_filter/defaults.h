// The defaults of ResonantFilterRequest (DESIGN.md §3.2, M ch. 6): what each number the request
// leaves 0, and each `optional` switch it leaves absent, stands for. The one place they are
// written; resonant_filter.proto's comments quote them, request.cc reads them
// (servotune/sdk/request_defaults.h). sample_time_s 0 is not a constant: it means the FRFs' own.
#pragma once

#include "servotune/sdk/request_defaults.h"
#include "servotune/v1/common.pb.h"

namespace servotune::resonant_filter {

struct RequestDefaults {
  Default<int> n_filters{"n_filters", 8};
  Default<double> min_spacing_hz{"min_spacing_hz", 100.0};  // between picked peaks [Hz]
  Default<double> zeta_r{"zeta_r", 0.05};
  Default<double> modulus_margin_db{"modulus_margin_db", 6.0};  // 1/|w_s| of (6.4c)
  Default<bool> stroke_limit{"stroke_limit", true};             // (6.4b)
  Default<bool> phase_condition{"phase_condition", true};       // (6.4d)
  Default<double> tolerance{"tolerance", 1e-3};                 // CCP: relative improvement
  Default<int> max_iterations{"max_iterations", 50};            // CCP iterations
  Default<double> trust_region{"trust_region", 0.5};            // initial radius
  Default<v1::ConicBackend> backend{"backend", v1::CONIC_BACKEND_NATIVE};
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::resonant_filter
