// The defaults of IlcRequest (DESIGN.md §3.4, M ch. 4-5): what each string the request leaves
// empty, each weight it leaves empty and band_tolerance left 0 stand for. The one place they are
// written; ilc.proto's comments quote them, request.cc reads them
// (servotune/sdk/request_defaults.h).
#pragma once

#include <string_view>

#include "lifted_update.h"
#include "servotune/sdk/request_defaults.h"

namespace servotune::ilc {

struct RequestDefaults {
  Default<std::string_view> mode{"mode", "basis"};
  Default<std::string_view> structure{"structure", "diagonal"};                 // M 5.43
  Default<std::string_view> differentiator{"differentiator", "multirate_zoh"};  // M 4.31
  Default<std::string_view> basis{"basis", "acceleration"};  // the one basis of an empty list
  Default<double> error_weight{"weights.error", 1.0};        // W_e
  Default<double> feedforward_weight{"weights.feedforward", 0.0};
  Default<double> feedforward_change_weight{"weights.feedforward_change", 0.0};
  Default<double> per_basis_weight{"weights.feedforward_per_basis", 0.0};
  Default<double> band_tolerance{"band_tolerance", kDefaultBandTolerance};  // lifted mode
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::ilc
