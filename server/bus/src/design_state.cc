#include "servotune/bus/design_state.h"

namespace servotune::bus {

const char* DesignStateName(DesignState state) {
  switch (state) {
    case DesignState::kAccepted:
      return "accepted";
    case DesignState::kRejected:
      return "rejected";
    case DesignState::kRunning:
      return "running";
    case DesignState::kDone:
      return "done";
    case DesignState::kFailed:
      return "failed";
    case DesignState::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

bool ParseDesignState(std::string_view name, DesignState* state) {
  for (DesignState s : {DesignState::kAccepted, DesignState::kRejected, DesignState::kRunning,
                        DesignState::kDone, DesignState::kFailed, DesignState::kCancelled}) {
    if (name == DesignStateName(s)) {
      *state = s;
      return true;
    }
  }
  return false;
}

bool IsFinal(DesignState state) {
  return state != DesignState::kAccepted && state != DesignState::kRunning;
}

}  // namespace servotune::bus
