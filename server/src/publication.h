// What the dispatcher publishes, in the order the server guarantees (dispatcher.h), and how long
// it stays on the bus. A request's final status (and result) is retained in the bus's durable
// history until `result_retention` has passed or more than `max_retained_results` are held; then
// it is retired (its instances leave the bus). A finished request is only published once it is in
// the job store, and marked published there after.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "job_queue.h"
#include "job_store.h"
#include "servotune/bus/messages.h"
#include "servotune/sdk/status.h"

namespace servotune::server {

// Where the dispatcher's answers go: the bus adapter in servotuned.
class DesignPublisher {
 public:
  virtual ~DesignPublisher() = default;
  virtual Status PublishStatus(const bus::DesignStatus& status) = 0;
  virtual Status PublishResult(const bus::DesignResult& result) = 0;
  // The request's status and result leave the bus (their retention is over).
  virtual void Retire(const std::string& request_id) = 0;
};

struct PublicationOptions {
  std::string server_id;
  std::chrono::milliseconds result_retention{std::chrono::hours(1)};
  size_t max_retained_results = 1024;
};

class Publication {
 public:
  Publication(PublicationOptions options, DesignPublisher* publisher, JobStore* store);

  // A status of `request_id` from this server, stamped now.
  bus::DesignStatus NewStatus(const std::string& request_id, bus::DesignState state) const;

  // Publishes the job's status `s` unless its final one is already out. Caller holds job->mutex.
  void JobStatusLocked(Job* job, const bus::DesignStatus& s);
  // The heartbeat: publishes the job's latest status again if none went out for `quiet` (a quiet
  // plugin still shows it is alive).
  void RepeatIfQuiet(Job* job, std::chrono::milliseconds quiet);

  // `rejected` with the reason; counted and retained like any final status.
  void Reject(const std::string& request_id, const Status& why);
  // The final status (and the result when done) of a finished record, then MarkPublished. A
  // result that cannot be published leaves the record unpublished: the next start tries again.
  void Finished(const JobRecord& record);

  // Counts a final state in the handled-since-start figures of ServerStatus.
  void CountFinal(bus::DesignState state);
  std::vector<std::pair<bus::DesignState, int64_t>> handled() const;

  // This process published the request's final status and has not retired it yet.
  bool Retained(const std::string& request_id) const;
  // Retires every request whose retention is over.
  void RetireExpired();

 private:
  void Publish(const bus::DesignStatus& s);
  void Retain(const std::string& request_id);

  const PublicationOptions options_;
  DesignPublisher* const publisher_;
  JobStore* const store_;

  mutable std::mutex mutex_;  // guards what follows
  std::map<bus::DesignState, int64_t> handled_;
  std::map<std::string, int64_t> retained_;  // request_id -> published at (Unix ms)
  std::deque<std::pair<int64_t, std::string>> retire_order_;
};

}  // namespace servotune::server
