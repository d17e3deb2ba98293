#include "servotune/formats/message_file.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>

#include <fstream>
#include <sstream>

#include "servotune/sdk/json.h"

namespace servotune::formats {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

bool IsBinaryProtoPath(const std::string& path) {
  return EndsWith(path, ".pb") || EndsWith(path, ".binpb");
}

std::unique_ptr<google::protobuf::Message> NewMessage(const std::string& type_name) {
  const auto* pool = google::protobuf::DescriptorPool::generated_pool();
  const auto* d = pool->FindMessageTypeByName(type_name);
  if (d == nullptr) d = pool->FindMessageTypeByName("servotune.v1." + type_name);
  if (d == nullptr) return nullptr;
  const auto* prototype = google::protobuf::MessageFactory::generated_factory()->GetPrototype(d);
  return prototype ? std::unique_ptr<google::protobuf::Message>(prototype->New()) : nullptr;
}

Status ReadMessageFile(const std::string& path, google::protobuf::Message* message) {
  if (!IsBinaryProtoPath(path)) return ReadJsonFile(path, message);
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument("", "cannot open '" + path + "'");
  std::stringstream bytes;
  bytes << in.rdbuf();
  message->Clear();
  if (!message->ParseFromString(bytes.str())) {
    return InvalidArgument("", "'" + path + "' is not a binary " + message->GetTypeName());
  }
  return Status::Ok();
}

Status WriteMessageFile(const std::string& path, const google::protobuf::Message& message) {
  if (!IsBinaryProtoPath(path)) return WriteJsonFile(path, message);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !message.SerializeToOstream(&out) || !out.flush()) {
    return InvalidArgument("", "cannot write '" + path + "'");
  }
  return Status::Ok();
}

}  // namespace servotune::formats
