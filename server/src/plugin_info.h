// A plugin as the server knows it: what a worker said in its hello (worker_protocol.h), what the
// envelope checks hold requests against, what ServerStatus lists.
#pragma once

#include <string>

namespace servotune::server {

struct PluginInfo {
  std::string name;
  std::string version;
  std::string request_type;  // full protobuf name of the request message
  std::string result_type;
};

}  // namespace servotune::server
