// `servotune design <plugin> --request r.json --local [--out res.json]`: the plugin runs in this
// process, loaded from the plugin directory exactly as the server's workers load it.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>

#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/plugin_loader.h"

namespace servotune::cli {
namespace {

std::unique_ptr<google::protobuf::Message> NewMessage(const std::string& type) {
  const auto* d = google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(type);
  if (d == nullptr) return nullptr;
  const auto* prototype = google::protobuf::MessageFactory::generated_factory()->GetPrototype(d);
  return prototype ? std::unique_ptr<google::protobuf::Message>(prototype->New()) : nullptr;
}

// The result bytes as a message of its type.
StatusOr<std::unique_ptr<google::protobuf::Message>> ParsePayload(const std::string& message_type,
                                                                  const std::string& bytes) {
  auto message = NewMessage(message_type);
  if (!message) return Status(StatusCode::kInternal, "unknown message type " + message_type);
  if (!message->ParseFromString(bytes)) {
    return Status(StatusCode::kInternal, "result is not a valid " + message_type);
  }
  return message;
}

}  // namespace

StatusOr<std::string> ReadInputFile(const std::string& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument(field, "cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Status DesignVerdict(const std::optional<v1::DesignOutcome>& outcome) {
  if (!outcome || outcome->feasible()) return {};
  std::string why = "the design is infeasible";
  if (!outcome->explanation().empty()) why += ": " + outcome->explanation();
  return StatusAt(StatusCode::kInfeasible, "feasible", why);
}

Status WriteResult(const CommandLine& cl, const std::string& message_type,
                   const std::string& bytes) {
  // The verdict and the report come from the DesignOutcome alone; the whole message is parsed
  // only for the JSON.
  auto outcome = ReadOutcome(bytes);
  if (!outcome.ok()) return outcome.status();
  auto message = ParsePayload(message_type, bytes);
  if (!message.ok()) return message.status();
  auto json = ToJson(**message);
  if (!json.ok()) return json.status();
  if (!cl.Has("out")) {
    std::cout << *json << "\n";
    return DesignVerdict(*outcome);
  }
  std::ofstream f(cl.Value("out"));
  if (!(f << *json << "\n")) {
    return InvalidArgument("--out", "cannot write '" + cl.Value("out") + "'");
  }
  if (*outcome) std::cout << (*outcome)->report();
  return DesignVerdict(*outcome);
}

StatusOr<std::string> JsonToPayload(const std::string& message_type, const std::string& json,
                                    const std::string& field) {
  auto message = NewMessage(message_type);
  if (!message) return Status(StatusCode::kInternal, "unknown message type " + message_type);
  if (Status s = ParseJson(json, message.get()); !s.ok()) return s.WithFieldPrefix(field);
  return message->SerializeAsString();
}

int RunDesign(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"request", "out", "plugin-dir", "timeout-s", "id"},
                             {"local", "server", "wait"});
  if (!cl.ok()) return Fail(cl.status());
  if (cl->positional.size() != 1) return Fail(InvalidArgument("plugin", "name one plugin"));
  const std::string plugin_name = cl->positional[0];
  if (cl->Has("local") == cl->Has("server")) {
    return Fail(InvalidArgument("--local/--server", "give exactly one of --local and --server"));
  }
  if (!cl->Has("request"))
    return Fail(InvalidArgument("--request", "a request JSON file is needed"));
  if (cl->Has("server")) return RunDesignRemote(plugin_name, *cl);

  const std::string dir = cl->Value("plugin-dir", plugin::DefaultPluginDirectory());
  plugin::PluginSet plugins = plugin::LoadPluginDirectory(dir);
  for (const auto& [path, why] : plugins.refused) {
    std::cerr << "servotune: refused plugin " << path << ": " << why.message() << "\n";
  }
  const plugin::LoadedPlugin* p = plugins.Find(plugin_name);
  if (p == nullptr) {
    return Fail(NotFound("plugin", "no plugin '" + plugin_name + "' in " + dir));
  }
  auto json = ReadInputFile(cl->Value("request"), "--request");
  if (!json.ok()) return Fail(json.status());
  auto payload = RequestPayload(p->request_type(), cl->Value("request"), *json);
  if (!payload.ok()) return Fail(payload.status());

  plugin::RunOutcome outcome = p->Run(*payload);
  if (!outcome.status.ok()) return Fail(outcome.status);
  if (Status s = WriteResult(*cl, p->result_type(), outcome.result); !s.ok()) return Fail(s);
  return 0;
}

int RunPlugins(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"plugin-dir"}, {});
  if (!cl.ok()) return Fail(cl.status());
  const std::string dir = cl->Value("plugin-dir", plugin::DefaultPluginDirectory());
  plugin::PluginSet plugins = plugin::LoadPluginDirectory(dir);
  for (const auto& [name, p] : plugins.plugins) {
    std::cout << name << " " << p->version() << "  " << p->request_type() << " -> "
              << p->result_type() << "\n";
  }
  for (const auto& [path, why] : plugins.refused) {
    std::cout << "refused " << path << ": " << why.message() << "\n";
  }
  return 0;
}

}  // namespace servotune::cli
