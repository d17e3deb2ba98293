// The dispatcher (DESIGN.md §5-6): takes design requests (plain C++ values, translated from the bus
// by the bus adapter; nothing here knows DDS), checks their envelope (envelope.h), persists them
// (job_store.h), runs them on the worker pool and publishes their status and result
// (publication.h; heartbeat.h keeps quiet ones alive).
//
// The order of events is the server's guarantee:
//   accepted:  JobStore::Accept, then `accepted` is published;
//   finished:  JobStore::Finish, then DesignResult and the final DesignStatus, then MarkPublished;
//   restart:   every finished-but-unpublished job is published, every accepted or running job
//   resumed.
// A request_id runs at most once to completion: a duplicate gets the first request's answer.
//
// How many requests run at once is the worker pool's size, and only that: the dispatcher runs one
// thread per worker.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "envelope.h"
#include "job_store.h"
#include "publication.h"
#include "servotune/bus/messages.h"
#include "servotune/sdk/status.h"
#include "worker_pool.h"

namespace servotune::server {

struct DispatcherOptions {
  std::string server_id;
  uint64_t max_payload_bytes = 64ull << 20;
  size_t max_queued = 1000;  // accepted requests waiting for a worker
  // Run time limit of a plugin; none given: 10 min for every plugin.
  std::function<std::chrono::milliseconds(const std::string& plugin)> plugin_timeout;
  std::chrono::milliseconds progress_interval{1000};  // running status at least this often
  std::chrono::milliseconds result_retention{std::chrono::hours(1)};
  size_t max_retained_results = 1024;
};

class Dispatcher {
 public:
  Dispatcher(DispatcherOptions options, JobStore* store, WorkerPool* pool,
             DesignPublisher* publisher);
  ~Dispatcher();  // Stop()
  Dispatcher(const Dispatcher&) = delete;
  Dispatcher& operator=(const Dispatcher&) = delete;

  // Publishes what a previous run finished but did not publish, resumes what it accepted but did
  // not finish, and starts the run threads (one per worker) and the heartbeat.
  Status Start();

  // A request from the bus. `sent_unix_ms` is when its writer wrote it: a duplicate of a finished
  // request sent before the answer existed (a redelivery of the original) is not answered twice.
  void Submit(const bus::DesignRequest& request, int64_t sent_unix_ms);
  void Cancel(const bus::CancelRequest& cancel);

  // Stops taking requests and leaves running ones in the job store for the next start (their
  // workers are told to stop); returns when the run threads have ended.
  void Stop();

  struct Load {
    int workers = 0;
    int busy = 0;
    int queued = 0;
    std::vector<std::pair<bus::DesignState, int64_t>> handled;  // final states since start
  };
  Load load() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace servotune::server
