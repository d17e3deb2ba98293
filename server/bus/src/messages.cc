#include "servotune/bus/messages.h"

namespace servotune::bus {

Status DesignStatus::error() const {
  if (state == DesignState::kAccepted || state == DesignState::kRunning ||
      state == DesignState::kDone) {
    return Status::Ok();
  }
  StatusCode c = static_cast<StatusCode>(code);
  if (c == StatusCode::kOk) c = StatusCode::kFailed;  // a failure without a code is still one
  return StatusAt(c, field, message);
}

const PluginDescription* ServerStatus::FindPlugin(const std::string& name) const {
  for (const auto& p : plugins) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

}  // namespace servotune::bus
