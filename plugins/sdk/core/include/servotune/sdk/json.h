// Protobuf JSON in and out (DESIGN.md §2: protobuf JSON is the canonical form of every request and
// result). Output keeps the proto field names (snake_case: "freq_hz", "sample_time_s") and prints
// every primitive field, zeros included, so a person reading a result sees every field.
//
// Note: the JSON mapping allows non-finite doubles ("NaN", "Infinity", "-Infinity"), so a parsed
// message may hold them; validators (e.g. frf::Validate) must reject them where they are not legal.
#pragma once

#include <string>
#include <string_view>

#include "servotune/sdk/status.h"

namespace google::protobuf {
class Message;
}

namespace servotune {

// Parses JSON into *message (cleared first). Unknown fields are an error. The message includes
// protobuf's parse error.
Status ParseJson(std::string_view json, google::protobuf::Message* message);

// The message as JSON, with proto field names and all primitive fields printed.
StatusOr<std::string> ToJson(const google::protobuf::Message& message, bool pretty = true);

// ParseJson of a whole file; errors name the path.
Status ReadJsonFile(const std::string& path, google::protobuf::Message* message);

// ToJson (pretty) written to path, replacing it; errors name the path.
Status WriteJsonFile(const std::string& path, const google::protobuf::Message& message);

}  // namespace servotune
