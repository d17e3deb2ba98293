// Plugin work runs in supervised worker processes (DESIGN.md §6): the server process never runs
// plugin code, so a plugin that crashes (SIGSEGV, abort), hangs or leaks fails its request and
// nothing else. Each worker is a long-lived `servotune-worker` process (worker_process.h) that
// dlopens the plugin directory and runs one request at a time, talking to the server over pipes
// (worker_protocol.h; one request's run: worker_run.h). A worker that dies is replaced.
//
// The pool's size is the server's one figure of concurrency: the dispatcher runs as many requests
// at once as the pool has workers (size()).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "plugin_info.h"
#include "servotune/sdk/status.h"
#include "worker_run.h"

namespace servotune::server {

struct WorkerPoolOptions {
  std::string worker_executable;  // path of servotune-worker
  std::string plugin_dir;
  int workers = 2;
  // After a cancel (or a deadline) the plugin gets this long to return CANCELLED before its worker
  // is killed and replaced.
  std::chrono::milliseconds cancel_grace{500};
  // Optional: worker lifecycle events (started, died and how, killed after a cancel or timeout,
  // respawn failed), one line each, for the server's log. Called from any thread.
  std::function<void(const std::string& event)> log;
};

class WorkerPool {
 public:
  // Starts the workers; fails if the worker cannot start. Sets SIGPIPE to ignored if it has its
  // default disposition (a write to a worker that died must fail, not kill the server). Plugins the
  // worker refused (wrong API version, no entry point) are listed in refused() with the reason, for
  // the server's log.
  static StatusOr<std::unique_ptr<WorkerPool>> Start(const WorkerPoolOptions& options);
  ~WorkerPool();  // stops the workers

  // How many requests run at once: the number of workers.
  int size() const;
  const std::vector<PluginInfo>& plugins() const;
  const std::vector<std::pair<std::string, std::string>>& refused() const;  // (path, reason)
  const PluginInfo* Find(const std::string& plugin) const;

  // Runs one request on a free worker, blocking the calling thread until it ends (thread-safe; at
  // most size() run at once, further callers wait). timeout 0 = none; it counts from the call,
  // so it includes waiting for a free worker. progress and cancelled are called on the calling
  // thread; cancelled is polled every 20 ms. A worker that dies before it started the request
  // (killed while idle) is replaced and the request sent once more: it never runs twice. Not to be
  // called concurrently with the destructor.
  WorkOutcome Run(const std::string& plugin, std::string_view request,
                  std::chrono::milliseconds timeout, const WorkProgressFn& progress,
                  const WorkCancelledFn& cancelled);

  int busy() const;
  // Process ids of the workers idle right now (for tests and diagnostics).
  std::vector<int> idle_worker_pids() const;

 private:
  WorkerPool() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace servotune::server
