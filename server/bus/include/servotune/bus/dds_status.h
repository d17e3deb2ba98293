// Cyclone DDS return codes as servotune Statuses: every dds_ call is checked and a failure names
// the call, the entity it was about and dds_strretcode's text ("dds_write(servotune/DesignResult):
// Timeout").
#pragma once

#include <dds/dds.h>

#include <string_view>

#include "servotune/sdk/status.h"

namespace servotune::bus {

// kUnavailable for timeouts (the peer is not there), kInternal otherwise.
Status DdsStatus(dds_return_t rc, std::string_view call, std::string_view what = {});

}  // namespace servotune::bus
