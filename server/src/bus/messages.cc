#include "bus/messages.h"

#include <chrono>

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

bool IsFinal(DesignState state) {
  return state != DesignState::kAccepted && state != DesignState::kRunning;
}

Status DesignStatus::error() const {
  if (state == DesignState::kAccepted || state == DesignState::kRunning ||
      state == DesignState::kDone) {
    return Status::Ok();
  }
  StatusCode c = static_cast<StatusCode>(code);
  if (c == StatusCode::kOk) c = StatusCode::kFailed;  // a failure without a code is still one
  return {c, message, field};
}

const PluginDescription* ServerStatus::FindPlugin(const std::string& name) const {
  for (const auto& p : plugins) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace servotune::bus
