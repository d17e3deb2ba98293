// The states of a design request (DESIGN.md §5, DesignStatus.state): the one enum that the bus,
// the server's job store and the clients share. No DDS here: the job store uses it too.
#pragma once

#include <string_view>

namespace servotune::bus {

enum class DesignState { kAccepted, kRejected, kRunning, kDone, kFailed, kCancelled };

const char* DesignStateName(DesignState state);  // "accepted", "rejected", ...
// The state DesignStateName() named; false for any other text.
bool ParseDesignState(std::string_view name, DesignState* state);

// Rejected, done, failed and cancelled end a request; accepted and running do not.
bool IsFinal(DesignState state);

}  // namespace servotune::bus
