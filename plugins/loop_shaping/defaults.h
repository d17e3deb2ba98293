// The defaults of LoopShapingRequest (B): what each number the request leaves 0 stands for. The
// one place the constant ones are written; loop_shaping.proto's comments quote them, request.cc
// reads them (servotune/sdk/request_defaults.h). The others follow from the request's bands:
// crossover_hz 0 = f_2, rolloff_hz 0 = 2 f_3, prewarp_hz 0 = crossover_hz, the performance band
// 0 = [f_2, f_3]; sample_time_s 0 means continuous only.
#pragma once

#include <cstdint>

#include "servotune/sdk/request_defaults.h"

namespace servotune::loop_shaping {

struct RequestDefaults {
  Default<double> derivative_gain{"derivative_gain", 0.3};  // Step 4
  Default<double> gamma_factor{"gamma_factor", 1.1};  // the central controller at 1.1 gamma_min
  Default<double> assumption10_max_ratio{"assumption10_max_ratio", 0.5};
  Default<uint32_t> max_biquad_order{"max_biquad_order", 60};
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::loop_shaping
