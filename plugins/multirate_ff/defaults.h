// The defaults of MultirateFfRequest (M ch. 2-3): what each number the request leaves 0 stands
// for. The one place they are written; multirate_ff.proto's comments quote them, multirate_ff.cc
// reads them (servotune/sdk/request_defaults.h).
#pragma once

#include <cstdint>

#include "servotune/sdk/request_defaults.h"

namespace servotune::multirate_ff {

struct RequestDefaults {
  Default<uint32_t> fine_steps{"fine_steps", 20};  // the evaluation grid delta / 20 (M 2.5)
};

inline constexpr RequestDefaults kDefaults{};

}  // namespace servotune::multirate_ff
