// Whole-file text I/O for the SDK's readers and writers. Errors name the path and the system's
// reason; they are kInvalidArgument, since the path came from the user.
#pragma once

#include <string>

#include "servotune/sdk/status.h"

namespace servotune::internal {

Status ReadTextFile(const std::string& path, std::string* text);
Status WriteTextFile(const std::string& path, const std::string& text);

}  // namespace servotune::internal
