// The three lists of status codes are one: servotune::StatusCode (the sdk and the server), the
// plugin ABI's SERVOTUNE_STATUS_* (servotune/plugin.h, what crosses the dlopen boundary) and
// servotune.v1.Status.Code (common.proto, what clients read). A code added to one and not the
// others fails to compile here.
#include "servotune/plugin.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune {
namespace {

constexpr bool Same(StatusCode code, int abi, v1::Status::Code proto) {
  return static_cast<int>(code) == abi && abi == static_cast<int>(proto);
}

static_assert(Same(StatusCode::kOk, SERVOTUNE_STATUS_OK, v1::Status::OK));
static_assert(Same(StatusCode::kInvalidArgument, SERVOTUNE_STATUS_INVALID_ARGUMENT,
                   v1::Status::INVALID_ARGUMENT));
static_assert(Same(StatusCode::kInfeasible, SERVOTUNE_STATUS_INFEASIBLE, v1::Status::INFEASIBLE));
static_assert(Same(StatusCode::kFailed, SERVOTUNE_STATUS_FAILED, v1::Status::FAILED));
static_assert(Same(StatusCode::kCancelled, SERVOTUNE_STATUS_CANCELLED, v1::Status::CANCELLED));
static_assert(Same(StatusCode::kDeadlineExceeded, SERVOTUNE_STATUS_DEADLINE_EXCEEDED,
                   v1::Status::DEADLINE_EXCEEDED));
static_assert(Same(StatusCode::kUnavailable, SERVOTUNE_STATUS_UNAVAILABLE,
                   v1::Status::UNAVAILABLE));
static_assert(Same(StatusCode::kInternal, SERVOTUNE_STATUS_INTERNAL, v1::Status::INTERNAL));
static_assert(Same(StatusCode::kNotFound, SERVOTUNE_STATUS_NOT_FOUND, v1::Status::NOT_FOUND));
// ... and no list is longer than the others.
static_assert(static_cast<int>(StatusCode::kNotFound) == v1::Status::Code_MAX);
static_assert(v1::Status::Code_ARRAYSIZE == SERVOTUNE_STATUS_NOT_FOUND + 1);

}  // namespace
}  // namespace servotune
