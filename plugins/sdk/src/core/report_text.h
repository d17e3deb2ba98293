// What the solvers' Summary reports are made of (servotune/sdk/text.h), under the names the sdk's
// sources use.
#pragma once

#include "servotune/sdk/text.h"

namespace servotune::internal {

using ::servotune::Clock;
using ::servotune::Format;
using ::servotune::Seconds;

}  // namespace servotune::internal
