#include "envelope.h"

#include <algorithm>
#include <string>

namespace servotune::server {
namespace {

constexpr size_t kMaxRequestIdLength = 200;
constexpr size_t kMaxNameLength = 256;

std::string Join(const std::vector<PluginInfo>& plugins) {
  std::string names;
  for (const auto& p : plugins) names += (names.empty() ? "" : ", ") + p.name;
  return names.empty() ? "none" : names;
}

Status CheckRequestId(const std::string& id) {
  if (id.empty()) return InvalidArgument("request_id", "is empty");
  if (id.size() > kMaxRequestIdLength) {
    return InvalidArgument("request_id", "is " + std::to_string(id.size()) +
                                             " characters long, more than " +
                                             std::to_string(kMaxRequestIdLength));
  }
  for (size_t i = 0; i < id.size(); ++i) {
    const unsigned char c = id[i];
    if (c <= 0x20 || c >= 0x7f) {
      return InvalidArgument("request_id", "character " + std::to_string(i) +
                                               " is not printable ASCII (spaces are not allowed)");
    }
  }
  return Status::Ok();
}

}  // namespace

Status ValidateEnvelope(const bus::DesignRequest& r, const std::vector<PluginInfo>& plugins,
                        uint64_t max_payload_bytes, int64_t now_unix_ms) {
  RETURN_IF_ERROR(CheckRequestId(r.request_id));
  if (r.api_version != bus::kBusApiVersion) {
    return InvalidArgument("api_version", std::to_string(r.api_version) +
                                              " is not the bus API version of this server (" +
                                              std::to_string(bus::kBusApiVersion) + ")");
  }
  if (r.client_id.size() > kMaxNameLength || r.machine_id.size() > kMaxNameLength) {
    return InvalidArgument(r.client_id.size() > kMaxNameLength ? "client_id" : "machine_id",
                           "is longer than " + std::to_string(kMaxNameLength) + " characters");
  }
  const auto plugin = std::find_if(plugins.begin(), plugins.end(),
                                   [&](const PluginInfo& p) { return p.name == r.plugin; });
  if (plugin == plugins.end()) {
    return NotFound("plugin",
                    "no plugin '" + r.plugin + "' on this server (it has: " + Join(plugins) + ")");
  }
  if (r.payload_type != plugin->request_type) {
    return InvalidArgument("payload_type", "'" + r.payload_type + "' is not what plugin '" +
                                               r.plugin + "' takes (" + plugin->request_type + ")");
  }
  if (r.payload.size() > max_payload_bytes) {
    return InvalidArgument("payload", std::to_string(r.payload.size()) +
                                          " bytes is more than the server's limit of " +
                                          std::to_string(max_payload_bytes) + " bytes");
  }
  if (!r.data.empty()) {
    return InvalidArgument("data",
                           "data references are not served by this server yet; send the "
                           "data in the payload");
  }
  if (r.deadline_unix_ms != 0 && r.deadline_unix_ms <= now_unix_ms) {
    return StatusAt(StatusCode::kDeadlineExceeded, "deadline_unix_ms",
                    "the deadline " + std::to_string(r.deadline_unix_ms) +
                        " passed before the request arrived (now " + std::to_string(now_unix_ms) +
                        ")");
  }
  return Status::Ok();
}

}  // namespace servotune::server
