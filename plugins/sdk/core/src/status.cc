#include "servotune/sdk/status.h"

namespace servotune {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
    case StatusCode::kInfeasible:
      return "infeasible";
    case StatusCode::kFailed:
      return "failed";
    case StatusCode::kCancelled:
      return "cancelled";
    case StatusCode::kDeadlineExceeded:
      return "deadline_exceeded";
    case StatusCode::kUnavailable:
      return "unavailable";
    case StatusCode::kInternal:
      return "internal";
    case StatusCode::kNotFound:
      return "not_found";
  }
  return "unknown";
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  std::string s = StatusCodeName(code_);
  s += ": ";
  if (!field_.empty()) s += field_ + ": ";
  s += message_;
  return s;
}

Status Status::WithFieldPrefix(const std::string& prefix) const {
  if (ok()) return *this;
  std::string field =
      field_.empty() ? prefix : (field_.front() == '[' ? prefix + field_ : prefix + "." + field_);
  return StatusAt(code_, std::move(field), message_);
}

}  // namespace servotune
