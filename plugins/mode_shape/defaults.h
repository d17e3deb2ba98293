// The defaults of ModeShapeRequest (DESIGN.md §3.3, H §4-5): what each number the request leaves
// 0, and `refine` left absent, stands for. The one place they are written; mode_shape.proto's
// comments quote them, request.cc reads them (servotune/sdk/request_defaults.h). ga.seed 0 is a
// seed like any other, and sample_time_s 0 means the controller's (then the plant's) own.
#pragma once

#include <cstdint>

#include "servotune/sdk/request_defaults.h"

namespace servotune::mode_shape {

struct RequestDefaults {
  Default<uint32_t> population{"ga.population", 100};  // H §5.3
  Default<uint32_t> generations{"ga.generations", 20};
  Default<bool> refine{"refine", true};  // Nelder-Mead after the GA
  Default<uint32_t> lines_per_mode{"lines_per_mode", 9};
  Default<double> circle_radius{"circle_radius", 0.5};  // |1 + lambda| >= r (H §4.2)
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::mode_shape
