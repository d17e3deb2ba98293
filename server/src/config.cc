#include "config.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "servotune/sdk/plugin_directory.h"

namespace servotune::server {
namespace {

constexpr uint64_t kDefaultMaxPayloadBytes = 64ull << 20;
constexpr uint32_t kMaxRetainedResultsCeiling = 4096;  // bus/topics.h kMaxRequestInstances

std::string HostName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "localhost";
  return host;
}

// servotune-worker sits next to servotuned in the build and install trees.
std::string WorkerNextToThisExecutable() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "servotune-worker";
  return (self.parent_path() / "servotune-worker").string();
}

Status CheckSeconds(double value, const std::string& field) {
  if (!std::isfinite(value) || value <= 0) {
    std::ostringstream os;
    os << value << " is not a positive number of seconds";
    return InvalidArgument(field, os.str());
  }
  return Status::Ok();
}

}  // namespace

StatusOr<v1::ServerConfig> LoadServerConfig(const std::string& path) {
  v1::ServerConfig config;
  if (!path.empty()) {
    std::ifstream in(path);
    if (!in) return InvalidArgument("--config", "cannot open '" + path + "'");
    std::stringstream text;
    text << in.rdbuf();
    google::protobuf::util::JsonParseOptions options;  // unknown fields rejected
    const auto st = google::protobuf::util::JsonStringToMessage(text.str(), &config, options);
    if (!st.ok()) {
      return InvalidArgument("--config",
                             "'" + path + "' is not a valid servotune.v1.ServerConfig in JSON: " +
                                 std::string(st.message()));
    }
  }
  return config;
}

Status ApplyDefaultsAndValidate(v1::ServerConfig* c) {
  if (c->server_id().empty()) c->set_server_id("servotuned@" + HostName());
  if (c->job_store().empty()) c->set_job_store("servotune-jobs.sqlite");
  if (c->plugin_dir().empty()) c->set_plugin_dir(plugin::DefaultPluginDirectory());
  if (c->worker_executable().empty()) c->set_worker_executable(WorkerNextToThisExecutable());
  if (c->workers() == 0) c->set_workers(2);
  if (c->log_level().empty()) c->set_log_level("info");

  v1::ServerLimits* l = c->mutable_limits();
  if (l->max_payload_bytes() == 0) l->set_max_payload_bytes(kDefaultMaxPayloadBytes);
  if (l->max_queued() == 0) l->set_max_queued(1000);
  if (l->default_timeout_s() == 0) l->set_default_timeout_s(600);
  if (l->cancel_grace_s() == 0) l->set_cancel_grace_s(0.5);
  if (l->progress_interval_s() == 0) l->set_progress_interval_s(1);

  v1::BusConfig* b = c->mutable_bus();
  if (b->status_period_ms() == 0) b->set_status_period_ms(1000);
  if (b->result_retention_s() == 0) b->set_result_retention_s(3600);
  if (b->max_retained_results() == 0) b->set_max_retained_results(1024);

  if (c->workers() > 64) {
    return InvalidArgument("workers", std::to_string(c->workers()) + " is more than 64");
  }
  if (c->server_id().size() > 128) {
    return InvalidArgument("server_id", "'" + c->server_id() + "' is longer than 128 characters");
  }
  if (b->domain_id() < 0 || b->domain_id() > 230) {
    return InvalidArgument("bus.domain_id", std::to_string(b->domain_id()) + " is not in 0..230");
  }
  if (b->max_retained_results() > kMaxRetainedResultsCeiling) {
    return InvalidArgument("bus.max_retained_results",
                           std::to_string(b->max_retained_results()) + " is more than " +
                               std::to_string(kMaxRetainedResultsCeiling));
  }
  RETURN_IF_ERROR(CheckSeconds(l->default_timeout_s(), "limits.default_timeout_s"));
  RETURN_IF_ERROR(CheckSeconds(l->cancel_grace_s(), "limits.cancel_grace_s"));
  RETURN_IF_ERROR(CheckSeconds(l->progress_interval_s(), "limits.progress_interval_s"));
  for (const auto& [name, seconds] : l->plugin_timeout_s()) {
    RETURN_IF_ERROR(CheckSeconds(seconds, "limits.plugin_timeout_s." + name));
  }
  const std::string level = c->log_level();
  if (level != "debug" && level != "info" && level != "warn" && level != "error") {
    return InvalidArgument("log_level", "'" + level + "' is not debug, info, warn or error");
  }
  return Status::Ok();
}

std::chrono::milliseconds PluginTimeout(const v1::ServerConfig& config, const std::string& plugin) {
  const auto& per_plugin = config.limits().plugin_timeout_s();
  auto it = per_plugin.find(plugin);
  const double seconds = it != per_plugin.end() ? it->second : config.limits().default_timeout_s();
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(seconds * 1000.0)));
}

}  // namespace servotune::server
