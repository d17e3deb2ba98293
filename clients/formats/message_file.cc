#include "servotune/formats/message_file.h"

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
