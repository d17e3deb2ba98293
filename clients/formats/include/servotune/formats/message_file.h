// Protobuf message files: binary protobuf for .pb / .binpb (large requests: an HDD request is
// ~7 MB binary against ~40 MB of JSON), protobuf JSON otherwise (DESIGN.md §2).
#pragma once

#include <memory>
#include <string>

#include "servotune/sdk/status.h"

namespace google::protobuf {
class Message;
}

namespace servotune::formats {

bool IsBinaryProtoPath(const std::string& path);

// An empty message of a generated type by its full name ("servotune.v1.PeakFilterRequest"; the
// "servotune.v1." may be left out), or null when there is no such type.
std::unique_ptr<google::protobuf::Message> NewMessage(const std::string& type_name);

// Reads *message (cleared first) from the file; JSON must have no unknown fields. Errors name the
// path.
Status ReadMessageFile(const std::string& path, google::protobuf::Message* message);
// Writes the message in the form the path's extension says.
Status WriteMessageFile(const std::string& path, const google::protobuf::Message& message);

}  // namespace servotune::formats
