#include "job_queue.h"

namespace servotune::server {

bool JobQueue::RunOrder::operator()(const std::shared_ptr<Job>& a,
                                    const std::shared_ptr<Job>& b) const {
  if (a->record.priority != b->record.priority) return a->record.priority > b->record.priority;
  return a->order < b->order;
}

void JobQueue::Push(std::shared_ptr<Job> job) {
  std::lock_guard lock(mutex_);
  job->order = next_order_++;
  active_[job->record.request_id] = job;
  queue_.insert(std::move(job));
  queued_.notify_one();
}

std::shared_ptr<Job> JobQueue::Pop() {
  std::unique_lock lock(mutex_);
  queued_.wait(lock, [&] { return closed_ || !queue_.empty(); });
  if (closed_) return nullptr;
  std::shared_ptr<Job> job = *queue_.begin();
  queue_.erase(queue_.begin());
  running_ += 1;
  return job;
}

void JobQueue::Done(const Job& job) {
  std::lock_guard lock(mutex_);
  running_ -= 1;
  active_.erase(job.record.request_id);
}

bool JobQueue::RemoveIfQueued(const std::shared_ptr<Job>& job) {
  std::lock_guard lock(mutex_);
  if (queue_.erase(job) == 0) return false;
  active_.erase(job->record.request_id);
  return true;
}

void JobQueue::Close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  queued_.notify_all();
}

std::shared_ptr<Job> JobQueue::Find(const std::string& request_id) const {
  std::lock_guard lock(mutex_);
  auto it = active_.find(request_id);
  return it == active_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Job>> JobQueue::Running() const {
  std::lock_guard lock(mutex_);
  std::vector<std::shared_ptr<Job>> running;
  for (const auto& [id, job] : active_) {
    if (queue_.count(job) == 0) running.push_back(job);
  }
  return running;
}

size_t JobQueue::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

int JobQueue::running() const {
  std::lock_guard lock(mutex_);
  return running_;
}

}  // namespace servotune::server
