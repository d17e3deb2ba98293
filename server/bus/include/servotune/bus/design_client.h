// The client side of the bus (DESIGN.md §5): find live servers, submit design requests, follow
// their status and collect their results. Used by the CLI's remote mode, the integration tests and
// the benchmarks. Single-threaded: call it from one thread.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "servotune/bus/messages.h"
#include "servotune/bus/participant.h"
#include "servotune/sdk/status.h"

namespace servotune::bus {

// What a client knows of one request.
struct RequestProgress {
  std::optional<DesignStatus> status;  // the latest one
  std::optional<DesignResult> result;
  int statuses_received = 0;
  int results_received = 0;  // a result published once arrives once

  // A final state was seen, and the result too when the state is done.
  bool complete() const;
};

class DesignClient {
 public:
  // client_id empty: "<host>-<pid>".
  static StatusOr<std::unique_ptr<DesignClient>> Open(const BusOptions& options,
                                                      std::string client_id = {});
  ~DesignClient();

  const std::string& client_id() const;
  uint32_t domain_id() const;

  // Waits until a live server is seen (one serving `plugin` when given, if any server does) and
  // this client's endpoints are matched with it. kUnavailable when none shows up within the
  // timeout.
  StatusOr<ServerStatus> WaitForServer(std::chrono::milliseconds timeout,
                                       const std::string& plugin = {});
  // The live servers seen so far, by server_id.
  std::vector<ServerStatus> Servers() const;

  // Keeps statuses and results of `request_id` from now on (others are dropped on arrival).
  void Track(const std::string& request_id);
  // Stops tracking and withdraws this client's request sample from the bus.
  Status Forget(const std::string& request_id);

  // Tracks the request and writes it.
  Status Submit(const DesignRequest& request);
  Status Cancel(const std::string& request_id, const std::string& reason = {});

  // Waits up to `timeout` for samples and processes what came; returns the tracked request ids
  // whose progress changed.
  StatusOr<std::vector<std::string>> Poll(std::chrono::milliseconds timeout);
  const RequestProgress* Find(const std::string& request_id) const;

  // Polls until `request_id` is complete. kDeadlineExceeded naming the last state after the
  // timeout. `on_status` sees every status that arrives for it.
  StatusOr<RequestProgress> Wait(const std::string& request_id, std::chrono::milliseconds timeout,
                                 const std::function<void(const DesignStatus&)>& on_status = {});

  // Polls until some status of `request_id` arrived (the durable one, when the request is known to
  // a server); false after the timeout.
  StatusOr<bool> WaitForAnyStatus(const std::string& request_id, std::chrono::milliseconds timeout);

  // Blocks until the servers acknowledged this client's requests and cancels (before exiting).
  Status Flush(std::chrono::milliseconds timeout);

 private:
  DesignClient() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A request id unique across clients and time: "<client_id>-<unix ms>-<random>".
std::string NewRequestId(const std::string& client_id);

}  // namespace servotune::bus
