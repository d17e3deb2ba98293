#include "heartbeat.h"

namespace servotune::server {

Heartbeat::Heartbeat(std::chrono::milliseconds interval, const JobQueue* jobs,
                     Publication* publication)
    : interval_(interval), jobs_(jobs), publication_(publication) {}

Heartbeat::~Heartbeat() { Stop(); }

void Heartbeat::Start() {
  std::lock_guard lock(mutex_);
  if (thread_.joinable() || stopping_) return;
  thread_ = std::thread([this] { Loop(); });
}

void Heartbeat::Stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wakeup_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Heartbeat::Loop() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    wakeup_.wait_for(lock, interval_ / 4);
    if (stopping_) break;
    lock.unlock();
    for (const auto& job : jobs_->Running()) publication_->RepeatIfQuiet(job.get(), interval_);
    publication_->RetireExpired();
    lock.lock();
  }
}

}  // namespace servotune::server
