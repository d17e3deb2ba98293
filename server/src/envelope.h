// The checks a design request passes before it is accepted: everything the server can tell without
// the plugin (api_version, request_id, client and machine ids, plugin, payload_type, payload size,
// data references, deadline). DESIGN.md §2: bad input gets an error naming the field.
#pragma once

#include <cstdint>
#include <vector>

#include "plugin_info.h"
#include "servotune/bus/messages.h"
#include "servotune/sdk/status.h"

namespace servotune::server {

// The first problem found, naming the field; ok when none.
Status ValidateEnvelope(const bus::DesignRequest& request, const std::vector<PluginInfo>& plugins,
                        uint64_t max_payload_bytes, int64_t now_unix_ms);

}  // namespace servotune::server
