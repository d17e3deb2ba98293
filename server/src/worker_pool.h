// Plugin work runs in supervised worker processes (DESIGN.md §6): the server process never runs
// plugin code, so a plugin that crashes (SIGSEGV, abort), hangs or leaks fails its request and
// nothing else. Each worker is a long-lived `servotune-worker` process that dlopens the plugin
// directory and runs one request at a time, talking to the server over pipes (framed messages:
// request, progress, result, cancel). A worker that dies is replaced.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::server {

struct PluginInfo {
  std::string name;
  std::string version;
  std::string request_type;
  std::string result_type;
};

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

struct WorkOutcome {
  // ok; the plugin's error; INTERNAL "plugin 'x' crashed: SIGSEGV (signal 11)" (or "... crashed:
  // exited with code 3"); DEADLINE_EXCEEDED; CANCELLED. After a cancel the plugin's own answer is
  // kept if it comes within the grace (normally CANCELLED; its result if it had just finished);
  // after the timeout the outcome is DEADLINE_EXCEEDED whatever the plugin answers.
  Status status;
  std::string result;  // result bytes when ok
};

using WorkProgressFn =
    std::function<void(double progress, int64_t iteration, double objective, std::string_view msg)>;
using WorkCancelledFn = std::function<bool()>;

class WorkerPool {
 public:
  // Starts the workers; fails if the worker cannot start. Sets SIGPIPE to ignored if it has its
  // default disposition (a write to a worker that died must fail, not kill the server). Plugins the
  // worker refused (wrong API version, no entry point) are listed in refused() with the reason, for
  // the server's log.
  static StatusOr<std::unique_ptr<WorkerPool>> Start(const WorkerPoolOptions& options);
  ~WorkerPool();  // stops the workers

  const std::vector<PluginInfo>& plugins() const;
  const std::vector<std::pair<std::string, std::string>>& refused() const;  // (path, reason)
  const PluginInfo* Find(const std::string& plugin) const;

  // Runs one request on a free worker, blocking the calling thread until it ends (thread-safe; at
  // most `workers` run at once, further callers wait). timeout 0 = none; it counts from the call,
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
