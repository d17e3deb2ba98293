// The one error type of the SDK: a code, a message a person reads, and the path of the field at
// fault. Returned, never thrown across the plugin ABI (STYLE.md "Errors and results").
#pragma once

#include <string>
#include <utility>

namespace servotune {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument = 1,  // bad input; the CLI exits 2
  kInfeasible = 2,       // the design problem has no solution; exit 3
  kFailed = 3,           // the method failed (numerical failure, iteration limit); exit 3
  kCancelled = 4,
  kDeadlineExceeded = 5,
  kUnavailable = 6,  // no server / timeout; exit 4
  kInternal = 7,
  kNotFound = 8,  // unknown plugin, unknown request id
};

const char* StatusCodeName(StatusCode code);

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message, std::string field = {})
      : code_(code), message_(std::move(message)), field_(std::move(field)) {}

  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const std::string& field() const { return field_; }

  // "invalid_argument: plant.freq_hz[17]: 12.5 is not greater than the previous 12.5"
  std::string ToString() const;

  // Prefixes the field path, so a nested validator can report "plant." + "freq_hz[17]".
  Status WithFieldPrefix(const std::string& prefix) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string field_;
};

inline Status InvalidArgument(std::string field, std::string message) {
  return {StatusCode::kInvalidArgument, std::move(message), std::move(field)};
}

// Value-or-error, for functions that produce something.
template <typename T>
class StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}          // NOLINT: implicit on purpose
  StatusOr(Status status) : status_(std::move(status)) {}  // NOLINT
  bool ok() const { return status_.ok(); }
  const Status& status() const { return status_; }
  const T& value() const& { return value_; }
  T& value() & { return value_; }
  T&& value() && { return std::move(value_); }
  const T& operator*() const& { return value_; }
  T& operator*() & { return value_; }
  const T* operator->() const { return &value_; }
  T* operator->() { return &value_; }

 private:
  Status status_;
  T value_{};
};

}  // namespace servotune
