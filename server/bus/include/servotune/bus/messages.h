// The bus topics (idl/servotune.idl) as plain C++ values. The bus adapter translates DDS samples to
// these, so the dispatcher and the CLI's logic never see a DDS type (STYLE.md "Bus code").
// Times are Unix epoch milliseconds, 0 = not set.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "servotune/bus/design_state.h"
#include "servotune/sdk/clock.h"
#include "servotune/sdk/status.h"

namespace servotune::bus {

// The envelope version DesignRequest.api_version must carry (servotune_bus_BUS_API_VERSION).
inline constexpr uint32_t kBusApiVersion = 1;

struct DataReference {
  std::string topic;  // "FrfMeasurement" or "ErrorTrace"
  std::string machine_id;
  std::string channel;
};

struct DesignRequest {
  std::string request_id;
  std::string client_id;
  std::string plugin;
  uint32_t api_version = kBusApiVersion;
  std::string payload_type;
  std::string payload;  // protobuf bytes
  int64_t deadline_unix_ms = 0;
  int32_t priority = 0;
  std::string machine_id;
  std::vector<DataReference> data;
};

struct DesignStatus {
  std::string request_id;
  std::string server_id;
  DesignState state = DesignState::kAccepted;
  int32_t code = 0;  // StatusCode / servotune.v1.Status.Code
  std::string message;
  std::string field;
  double progress = -1;  // 0..1 while running, < 0 unknown
  int64_t iteration = 0;
  double objective = 0;
  int32_t attempt = 0;
  int64_t time_unix_ms = 0;

  // The error a rejected / failed / cancelled status carries (ok otherwise).
  Status error() const;
};

struct DesignResult {
  std::string request_id;
  std::string server_id;
  std::string plugin;
  std::string payload_type;
  std::string payload;  // protobuf bytes
  int64_t finished_unix_ms = 0;
};

struct CancelRequest {
  std::string request_id;
  std::string client_id;
  std::string reason;
};

struct PluginDescription {
  std::string name;
  std::string version;
  std::string request_type;
  std::string result_type;
};

struct ServerStatus {
  std::string server_id;
  std::string version;
  uint32_t api_version = kBusApiVersion;
  uint32_t plugin_api_version = 0;
  std::vector<PluginDescription> plugins;
  uint32_t workers = 0;
  uint32_t busy = 0;
  uint32_t queued = 0;
  double load = 0;
  std::vector<std::pair<DesignState, int64_t>> jobs;  // handled since start, by final state
  uint64_t max_payload_bytes = 0;
  int64_t started_unix_ms = 0;
  int64_t time_unix_ms = 0;
  std::string host;
  int32_t pid = 0;

  const PluginDescription* FindPlugin(const std::string& name) const;
};

struct FrfMeasurement {
  std::string machine_id;
  std::string channel;
  int64_t sequence_number = 0;
  int64_t measured_unix_ms = 0;
  std::string payload_type;
  std::string payload;
};

struct ErrorTrace {
  std::string machine_id;
  std::string channel;
  int64_t sequence_number = 0;
  int64_t recorded_unix_ms = 0;
  double sample_time_s = 0;
  std::string payload_type;
  std::string payload;
};

// What a reader learnt with a sample besides its content.
struct SampleInfo {
  bool valid_data = true;         // false: only the key fields are set (an instance state change)
  bool instance_alive = true;     // false: disposed, or no writer is alive any more
  int64_t source_unix_ms = 0;     // when the writer wrote it
  int64_t reception_unix_ms = 0;  // when this process took it
  uint64_t writer = 0;            // the writer's instance handle (tells two servers apart)
};

template <typename Message>
struct Received {
  Message message;
  SampleInfo info;
};

// The one wall clock (servotune/sdk/clock.h), under the name the bus code has always used.
using ::servotune::NowUnixMs;

}  // namespace servotune::bus
