// servotuned's configuration: a JSON file mapping onto servotune.v1.ServerConfig
// (idl/proto/servotune/v1/server_config.proto), defaults for everything left out, then command-line
// overrides. With no file at all the server runs on loopback DDS with its job store in the working
// directory.
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "servotune/sdk/status.h"
#include "servotune/v1/server_config.pb.h"

namespace servotune::server {

// Reads `path` (protobuf JSON; unknown fields are an error naming them). Empty path: all defaults.
StatusOr<v1::ServerConfig> LoadServerConfig(const std::string& path);

// Fills every unset field with its default (server_config.proto) and checks ranges, naming the
// field.
Status ApplyDefaultsAndValidate(v1::ServerConfig* config);

// The run time limit of `plugin` under `config` (validated).
std::chrono::milliseconds PluginTimeout(const v1::ServerConfig& config, const std::string& plugin);

}  // namespace servotune::server
