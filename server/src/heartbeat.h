// The dispatcher's clock thread (DESIGN.md §5: progress at least every second on long work). It
// wakes four times per progress interval; each time, every running job whose status has not gone
// out for a whole interval is published again, and the results whose retention is over are retired.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "job_queue.h"
#include "publication.h"

namespace servotune::server {

class Heartbeat {
 public:
  Heartbeat(std::chrono::milliseconds interval, const JobQueue* jobs, Publication* publication);
  ~Heartbeat();  // Stop()
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

  void Start();
  // Returns when the thread has ended.
  void Stop();

 private:
  void Loop();

  const std::chrono::milliseconds interval_;
  const JobQueue* const jobs_;
  Publication* const publication_;

  std::mutex mutex_;
  std::condition_variable wakeup_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace servotune::server
