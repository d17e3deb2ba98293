// The accepted requests the dispatcher holds in memory: queued ones in run order (highest priority
// first, first come first served among equals) and every active one (queued or running) by
// request id. The run threads block in Pop(); Close() ends them.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "job_store.h"
#include "servotune/bus/messages.h"
#include "servotune/sdk/clock.h"

namespace servotune::server {

// One accepted request while it is queued or running.
struct Job {
  JobRecord record;
  uint64_t order = 0;  // arrival, for FIFO among equal priorities (set by JobQueue::Push)
  std::atomic<bool> cancel_requested{false};

  std::mutex mutex;           // guards what follows and orders this job's status publications
  std::string cancel_reason;  // written before cancel_requested turns true
  bus::DesignStatus status;   // the latest published (or, while running, reported) status
  Clock::time_point last_published{};
  bool finished = false;  // the final status is out: no heartbeat after it
};

class JobQueue {
 public:
  JobQueue() = default;
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // Queues `job` (and makes it active).
  void Push(std::shared_ptr<Job> job);
  // Blocks until a job is queued, then hands out the first and counts it running; nullptr once
  // Close() was called (queued jobs stay where they are).
  std::shared_ptr<Job> Pop();
  // A job Pop() handed out has ended: it is no longer active.
  void Done(const Job& job);
  // Takes `job` out if it is still queued (not handed out by Pop): true then, and it is no longer
  // active.
  bool RemoveIfQueued(const std::shared_ptr<Job>& job);
  void Close();

  // The active job of `request_id`, or nullptr.
  std::shared_ptr<Job> Find(const std::string& request_id) const;
  std::vector<std::shared_ptr<Job>> Running() const;
  size_t queued() const;
  int running() const;

 private:
  struct RunOrder {
    bool operator()(const std::shared_ptr<Job>& a, const std::shared_ptr<Job>& b) const;
  };

  mutable std::mutex mutex_;  // guards what follows
  std::condition_variable queued_;
  std::set<std::shared_ptr<Job>, RunOrder> queue_;
  std::map<std::string, std::shared_ptr<Job>> active_;  // queued or running
  uint64_t next_order_ = 0;
  int running_ = 0;
  bool closed_ = false;
};

}  // namespace servotune::server
