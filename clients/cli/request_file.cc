// A request file's payload: binary protobuf when the path ends in .pb / .binpb (large requests:
// the full HDD request is ~7 MB binary against ~40 MB of JSON), protobuf JSON otherwise.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>

#include <memory>

#include "commands.h"
#include "servotune/formats/message_file.h"

namespace servotune::cli {

StatusOr<std::string> RequestPayload(const std::string& message_type, const std::string& path,
                                     const std::string& content) {
  if (!formats::IsBinaryProtoPath(path)) return JsonToPayload(message_type, content);
  const auto* d =
      google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(message_type);
  if (d == nullptr) return Status(StatusCode::kInternal, "unknown message type " + message_type);
  std::unique_ptr<google::protobuf::Message> message(
      google::protobuf::MessageFactory::generated_factory()->GetPrototype(d)->New());
  if (!message->ParseFromString(content)) {
    return InvalidArgument("--request", "'" + path + "' is not a binary " + message_type);
  }
  return content;
}

}  // namespace servotune::cli
