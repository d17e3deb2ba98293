#include "servotune/bus/dds_status.h"

#include <string>

namespace servotune::bus {

Status DdsStatus(dds_return_t rc, std::string_view call, std::string_view what) {
  if (rc >= 0) return Status::Ok();
  std::string message(call);
  if (!what.empty()) message.append("(").append(what).append(")");
  message.append(": ").append(dds_strretcode(rc));
  const StatusCode code =
      rc == DDS_RETCODE_TIMEOUT ? StatusCode::kUnavailable : StatusCode::kInternal;
  return {code, message};
}

}  // namespace servotune::bus
