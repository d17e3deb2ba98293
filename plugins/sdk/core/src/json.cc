#include "servotune/sdk/json.h"

#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>

#include "servotune/sdk/text_file.h"

namespace servotune {

Status ParseJson(std::string_view json, google::protobuf::Message* message) {
  message->Clear();
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), message, options);
  if (status.ok()) return Status::Ok();
  const auto text = status.message();
  return InvalidArgument("", "invalid JSON for " + message->GetTypeName() + ": " +
                                 std::string(text.data(), text.size()));
}

StatusOr<std::string> ToJson(const google::protobuf::Message& message, bool pretty) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = pretty;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    const auto text = status.message();
    return Internal("cannot write " + message.GetTypeName() +
                    " as JSON: " + std::string(text.data(), text.size()));
  }
  return json;
}

Status ReadJsonFile(const std::string& path, google::protobuf::Message* message) {
  std::string text;
  RETURN_IF_ERROR(internal::ReadTextFile(path, &text));
  Status status = ParseJson(text, message);
  if (!status.ok()) return InvalidArgument(status.field(), path + ": " + status.message());
  return Status::Ok();
}

Status WriteJsonFile(const std::string& path, const google::protobuf::Message& message) {
  StatusOr<std::string> json = ToJson(message, /*pretty=*/true);
  if (!json.ok()) return json.status();
  if (json->empty() || json->back() != '\n') json->push_back('\n');
  return internal::WriteTextFile(path, *json);
}

}  // namespace servotune
