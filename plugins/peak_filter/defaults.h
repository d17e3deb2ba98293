// The defaults of PeakFilterRequest, the thesis' values (M §7.4.2): what each number the request
// leaves 0 (or a repeated field it leaves empty) stands for. The one place they are written;
// peak_filter.proto's comments quote them, request.cc reads them
// (servotune/sdk/request_defaults.h).
#pragma once

#include "servotune/sdk/request_defaults.h"
#include "servotune/v1/common.pb.h"

namespace servotune::peak_filter {

struct RequestDefaults {
  Default<double> gain_margin_db{"gain_margin_db", 4.0};  // g_m of the circle (7.14-7.15)
  Default<double> phase_margin_deg{"phase_margin_deg", 20.0};
  Default<double> beta{"beta", 2.0};  // rho / eta >= beta (7.22)
  Default<double> alpha_min{"alpha_min", 1e5};
  Default<double> alpha_max{"alpha_max", 1e7};
  Default<double> tolerance{"tolerance", 1.01};  // alpha_ng / alpha_ok
  Default<double> rho_init{"rho_init", 1e-2};
  Default<double> eta_init{"eta_init", 1e-3};
  // [lower, upper) x f_c of the generalized Gershgorin condition (7.21).
  Default<double> band_lower{"gershgorin_band[0]", 0.5};
  Default<double> band_upper{"gershgorin_band[1]", 2.0};
  Default<v1::ConicBackend> backend{"backend", v1::CONIC_BACKEND_NATIVE};
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::peak_filter
