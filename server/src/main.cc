// servotuned: the design server (DESIGN.md §6).
//   servotuned [--config file.json] [--job-store path] [--server-id id] [--plugin-dir dir]
//              [--workers n] [--domain id] [--log-level level]
// Runs until SIGTERM or SIGINT; then it stops taking requests, leaves running ones in the job store
// for the next start, withdraws its ServerStatus and exits 0.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>

#include "bus_adapter.h"
#include "config.h"
#include "dispatcher.h"
#include "servotune/plugin.h"
#include "servotune/sdk/log.h"
#include "sqlite_job_store.h"
#include "worker_pool.h"

namespace {

namespace st = servotune;
namespace server = servotune::server;
namespace log = servotune::log;

std::atomic<bool> stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");

void OnStopSignal(int) { stop_requested = true; }

constexpr const char* kUsage =
    "usage: servotuned [--config file.json] [--job-store path] [--server-id id]\n"
    "                  [--plugin-dir dir] [--workers n] [--domain id] [--log-level level]\n";

struct Overrides {
  std::string config_path;
  std::string job_store, server_id, plugin_dir, log_level;
  int workers = -1;
  int domain = -1;
};

st::Status ParseInt(const std::string& flag, const char* text, int lo, int hi, int* out) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (*text == '\0' || *end != '\0' || v < lo || v > hi) {
    return st::InvalidArgument(flag, std::string("'") + text + "' is not an integer in " +
                                         std::to_string(lo) + ".." + std::to_string(hi));
  }
  *out = static_cast<int>(v);
  return st::Status::Ok();
}

st::StatusOr<Overrides> ParseArgs(int argc, char** argv) {
  Overrides o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (i + 1 >= argc) return st::InvalidArgument(flag, "needs a value (or is unknown)");
    const char* value = argv[++i];
    if (flag == "--config") {
      o.config_path = value;
    } else if (flag == "--job-store") {
      o.job_store = value;
    } else if (flag == "--server-id") {
      o.server_id = value;
    } else if (flag == "--plugin-dir") {
      o.plugin_dir = value;
    } else if (flag == "--log-level") {
      o.log_level = value;
    } else if (flag == "--workers") {
      RETURN_IF_ERROR(ParseInt(flag, value, 1, 64, &o.workers));
    } else if (flag == "--domain") {
      RETURN_IF_ERROR(ParseInt(flag, value, 0, 230, &o.domain));
    } else {
      return st::InvalidArgument(flag, "unknown option");
    }
  }
  return o;
}

std::string HostName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "localhost";
  return host;
}

int Fail(const char* event, const st::Status& status, int code) {
  log::Error(event, {{"error", status.ToString()}});
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  auto overrides = ParseArgs(argc, argv);
  if (!overrides.ok()) {
    std::cerr << "servotuned: " << overrides.status().ToString() << "\n" << kUsage;
    return 2;
  }
  auto config = server::LoadServerConfig(overrides->config_path);
  if (!config.ok()) return Fail("bad_config", config.status(), 2);
  if (!overrides->job_store.empty()) config->set_job_store(overrides->job_store);
  if (!overrides->server_id.empty()) config->set_server_id(overrides->server_id);
  if (!overrides->plugin_dir.empty()) config->set_plugin_dir(overrides->plugin_dir);
  if (!overrides->log_level.empty()) config->set_log_level(overrides->log_level);
  if (overrides->workers > 0) config->set_workers(overrides->workers);
  if (overrides->domain >= 0) config->mutable_bus()->set_domain_id(overrides->domain);
  if (auto s = server::ApplyDefaultsAndValidate(&*config); !s.ok()) {
    return Fail("bad_config", s, 2);
  }
  log::Level level = log::Level::kInfo;
  log::ParseLevel(config->log_level(), &level);
  log::SetLevel(level);

  struct sigaction stop_action {};
  stop_action.sa_handler = OnStopSignal;
  sigemptyset(&stop_action.sa_mask);
  sigaction(SIGTERM, &stop_action, nullptr);
  sigaction(SIGINT, &stop_action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a worker that dies mid-write must not kill the server

  const servotune::v1::ServerConfig& c = *config;
  const int64_t started_unix_ms = st::NowUnixMs();
  log::Info("starting",
            {{"server_id", c.server_id()},
             {"version", SERVOTUNE_VERSION},
             {"config", overrides->config_path},
             {"job_store", c.job_store()},
             {"plugin_dir", c.plugin_dir()},
             {"workers", c.workers()},
             {"max_payload_bytes", static_cast<int64_t>(c.limits().max_payload_bytes())},
             {"pid", static_cast<int>(getpid())}});

  server::SqliteJobStoreOptions store_options;
  store_options.synchronous_full = c.job_store_synchronous_full();
  auto store = server::OpenSqliteJobStore(c.job_store(), store_options);
  if (!store.ok()) return Fail("job_store_failed", store.status(), 1);

  server::WorkerPoolOptions pool_options;
  pool_options.worker_executable = c.worker_executable();
  pool_options.plugin_dir = c.plugin_dir();
  pool_options.workers = static_cast<int>(c.workers());
  pool_options.cancel_grace =
      std::chrono::milliseconds(static_cast<int64_t>(c.limits().cancel_grace_s() * 1000));
  auto pool = server::WorkerPool::Start(pool_options);
  if (!pool.ok()) return Fail("worker_pool_failed", pool.status(), 1);
  for (const auto& [path, why] : (*pool)->refused()) {
    log::Warn("plugin_refused", {{"path", path}, {"reason", why}});
  }
  for (const auto& p : (*pool)->plugins()) {
    log::Info("plugin_loaded", {{"plugin", p.name},
                                {"version", p.version},
                                {"request_type", p.request_type},
                                {"result_type", p.result_type}});
  }

  st::bus::BusOptions bus_options;
  // 0 is also "not set" in the config: then $SERVOTUNE_DDS_DOMAIN decides (else 0).
  bus_options.domain_id =
      c.bus().domain_id() != 0 || overrides->domain == 0 ? c.bus().domain_id() : -1;
  bus_options.dds_config = c.bus().dds_config();
  auto adapter = server::BusAdapter::Open(bus_options);
  if (!adapter.ok()) return Fail("bus_failed", adapter.status(), 1);

  server::DispatcherOptions options;
  options.server_id = c.server_id();
  options.max_payload_bytes = c.limits().max_payload_bytes();
  options.max_queued = c.limits().max_queued();
  options.plugin_timeout = [&c](const std::string& plugin) {
    return server::PluginTimeout(c, plugin);
  };
  options.progress_interval =
      std::chrono::milliseconds(static_cast<int64_t>(c.limits().progress_interval_s() * 1000));
  options.result_retention = std::chrono::seconds(c.bus().result_retention_s());
  options.max_retained_results = c.bus().max_retained_results();
  server::Dispatcher dispatcher(options, store->get(), pool->get(), adapter->get());
  if (auto s = dispatcher.Start(); !s.ok()) return Fail("resume_failed", s, 1);

  const std::string host = HostName();
  auto server_status = [&]() {
    st::bus::ServerStatus s;
    s.server_id = c.server_id();
    s.version = SERVOTUNE_VERSION;
    s.api_version = st::bus::kBusApiVersion;
    s.plugin_api_version = SERVOTUNE_PLUGIN_API_VERSION;
    for (const auto& p : (*pool)->plugins()) {
      s.plugins.push_back({p.name, p.version, p.request_type, p.result_type});
    }
    const server::Dispatcher::Load load = dispatcher.load();
    s.workers = static_cast<uint32_t>(load.workers);
    s.busy = static_cast<uint32_t>(load.busy);
    s.queued = static_cast<uint32_t>(load.queued);
    s.load = load.workers > 0 ? static_cast<double>(load.busy) / load.workers : 0.0;
    s.jobs = load.handled;
    s.max_payload_bytes = c.limits().max_payload_bytes();
    s.started_unix_ms = started_unix_ms;
    s.time_unix_ms = st::NowUnixMs();
    s.host = host;
    s.pid = static_cast<int32_t>(getpid());
    return s;
  };
  log::Info("serving", {{"server_id", c.server_id()},
                        {"domain_id", static_cast<int64_t>((*adapter)->domain_id())},
                        {"dds_config", (*adapter)->dds_config()},
                        {"plugins", static_cast<int64_t>((*pool)->plugins().size())}});
  const st::Status served =
      (*adapter)->Serve(&dispatcher, server_status,
                        std::chrono::milliseconds(c.bus().status_period_ms()), stop_requested);

  log::Info("stopping", {{"server_id", c.server_id()}});
  dispatcher.Stop();
  if (auto s = (*adapter)->Withdraw(c.server_id()); !s.ok()) {
    log::Warn("withdraw_failed", {{"error", s.ToString()}});
  }
  if (!served.ok()) return Fail("bus_failed", served, 1);
  log::Info("stopped", {{"server_id", c.server_id()}});
  return 0;
}
