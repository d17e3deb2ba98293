// A request file's payload: binary protobuf when the path ends in .pb / .binpb (large requests:
// the full HDD request is ~7 MB binary against ~40 MB of JSON), protobuf JSON otherwise.
#include <google/protobuf/message.h>

#include <memory>

#include "commands.h"
#include "servotune/formats/message_file.h"

namespace servotune::cli {

StatusOr<std::string> RequestPayload(const std::string& message_type, const std::string& path,
                                     const std::string& content) {
  if (!formats::IsBinaryProtoPath(path)) return JsonToPayload(message_type, content);
  std::unique_ptr<google::protobuf::Message> message = formats::NewMessage(message_type);
  if (!message) return Status(StatusCode::kInternal, "unknown message type " + message_type);
  if (!message->ParseFromString(content)) {
    return InvalidArgument("--request", "'" + path + "' is not a binary " + message_type);
  }
  return content;
}

}  // namespace servotune::cli
