// The one error type of servotune: a code, the path of the field at fault and a message a person
// reads. Returned, never thrown across the plugin ABI (STYLE.md "Errors and results").
//
// One argument order everywhere: the code, then the field (when there is one), then the message,
// as ToString() prints them:
//   Status(StatusCode::kFailed, "CHOLMOD failed")
//   StatusAt(StatusCode::kFailed, "weights.w_e", "M is not positive definite")
//   InvalidArgument("plant.freq_hz[17]", "12.5 is not greater than the previous 12.5")
// The three-argument constructor is deleted: it used to take (code, message, field), and code
// written in that order must fail to compile rather than swap the two strings silently.
//
// RETURN_IF_ERROR(expr) and ASSIGN_OR_RETURN(lhs, expr) (as in absl) keep the happy path reading
// straight down:
//   ASSIGN_OR_RETURN(auto store, OpenSqliteJobStore(path));
//   RETURN_IF_ERROR(store->MarkRunning(id));
#pragma once

#include <string>
#include <utility>

namespace servotune {

// The same numbers as servotune.v1.Status.Code (common.proto) and the SERVOTUNE_STATUS_* codes of
// the plugin ABI (servotune/plugin.h); static_asserts in the sdk and the plugin host tie them.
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
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}
  Status(StatusCode, std::string, std::string) = delete;  // StatusAt(code, field, message)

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

  friend Status StatusAt(StatusCode code, std::string field, std::string message);
};

// A Status naming the field at fault.
inline Status StatusAt(StatusCode code, std::string field, std::string message) {
  Status status(code, std::move(message));
  status.field_ = std::move(field);
  return status;
}

// The codes that are used often enough to deserve a name. Field first, as everywhere.
inline Status InvalidArgument(std::string field, std::string message) {
  return StatusAt(StatusCode::kInvalidArgument, std::move(field), std::move(message));
}
inline Status NotFound(std::string field, std::string message) {
  return StatusAt(StatusCode::kNotFound, std::move(field), std::move(message));
}
inline Status Internal(std::string message) { return {StatusCode::kInternal, std::move(message)}; }
inline Status Unavailable(std::string message) {
  return {StatusCode::kUnavailable, std::move(message)};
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

// Returns the Status `expr` from the enclosing function unless it is ok.
#define RETURN_IF_ERROR(expr)                                                    \
  do {                                                                           \
    if (::servotune::Status servotune_status_ = (expr); !servotune_status_.ok()) \
      return servotune_status_;                                                  \
  } while (false)

// `lhs = value of expr` when the StatusOr `expr` is ok, else returns its Status from the enclosing
// function. `lhs` may declare a variable (ASSIGN_OR_RETURN(auto x, Make())), which then lives in
// the enclosing scope; so the macro is one statement, not a block.
#define ASSIGN_OR_RETURN(lhs, expr) \
  SERVOTUNE_ASSIGN_OR_RETURN_IMPL(SERVOTUNE_STATUS_CONCAT(servotune_statusor_, __LINE__), lhs, expr)

#define SERVOTUNE_ASSIGN_OR_RETURN_IMPL(statusor, lhs, expr) \
  auto statusor = (expr);                                    \
  if (!statusor.ok()) return statusor.status();              \
  lhs = std::move(statusor).value()
#define SERVOTUNE_STATUS_CONCAT(a, b) SERVOTUNE_STATUS_CONCAT_INNER(a, b)
#define SERVOTUNE_STATUS_CONCAT_INNER(a, b) a##b
