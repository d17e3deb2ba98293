#include "plugin_call.h"

#include <algorithm>
#include <chrono>

namespace servotune::sim {

StatusOr<PluginCall> LocalPluginCall(const std::string& name, const std::string& plugin_dir,
                                     std::shared_ptr<plugin::PluginSet>* keep) {
  *keep = std::make_shared<plugin::PluginSet>(plugin::LoadPluginDirectory(plugin_dir));
  const plugin::LoadedPlugin* p = (*keep)->Find(name);
  if (p == nullptr) return NotFound("--plugin-dir", "no plugin '" + name + "' in " + plugin_dir);
  return PluginCall([p](const std::string& payload) -> StatusOr<std::string> {
    plugin::RunOutcome outcome = p->Run(payload);
    if (!outcome.status.ok()) return outcome.status;
    return outcome.result;
  });
}

StatusOr<PluginCall> ServerPluginCall(const std::string& name, double timeout_s,
                                      std::shared_ptr<bus::DesignClient>* keep) {
  auto client = bus::DesignClient::Open(bus::BusOptions{});
  if (!client.ok()) return client.status();
  const auto discovery =
      std::chrono::milliseconds(static_cast<int64_t>(std::min(timeout_s, 10.0) * 1000));
  auto server = (*client)->WaitForServer(discovery, name);
  if (!server.ok()) return server.status();
  const bus::PluginDescription* described = server->FindPlugin(name);
  if (described == nullptr)
    return NotFound("plugin", "server " + server->server_id + " has no plugin '" + name + "'");
  *keep = std::shared_ptr<bus::DesignClient>(std::move(*client));
  bus::DesignClient* c = keep->get();
  const std::string payload_type = described->request_type;
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  return PluginCall(
      [c, name, payload_type, timeout](const std::string& payload) -> StatusOr<std::string> {
        bus::DesignRequest request;
        request.request_id = bus::NewRequestId(c->client_id());
        request.client_id = c->client_id();
        request.plugin = name;
        request.payload_type = payload_type;
        request.payload = payload;
        if (Status s = c->Submit(request); !s.ok()) return s;
        auto done = c->Wait(request.request_id, timeout);
        if (!done.ok()) return done.status();
        c->Forget(request.request_id);
        if (Status s = done->status->error(); !s.ok()) return s;
        return done->result->payload;
      });
}

}  // namespace servotune::sim
