#include "publication.h"

#include "servotune/sdk/log.h"

namespace servotune::server {

using bus::DesignState;

Publication::Publication(PublicationOptions options, DesignPublisher* publisher, JobStore* store)
    : options_(std::move(options)), publisher_(publisher), store_(store) {}

bus::DesignStatus Publication::NewStatus(const std::string& request_id, DesignState state) const {
  bus::DesignStatus s;
  s.request_id = request_id;
  s.server_id = options_.server_id;
  s.state = state;
  s.time_unix_ms = NowUnixMs();
  return s;
}

void Publication::Publish(const bus::DesignStatus& s) {
  if (Status st = publisher_->PublishStatus(s); !st.ok()) {
    log::Error("publish_status_failed", {{"request_id", s.request_id},
                                         {"state", bus::DesignStateName(s.state)},
                                         {"error", st.ToString()}});
  }
}

void Publication::JobStatusLocked(Job* job, const bus::DesignStatus& s) {
  if (job->finished) return;
  job->status = s;
  job->last_published = Clock::now();
  Publish(s);
}

void Publication::RepeatIfQuiet(Job* job, std::chrono::milliseconds quiet) {
  std::lock_guard lock(job->mutex);
  if (Clock::now() - job->last_published < quiet) return;
  bus::DesignStatus s = job->status;
  s.time_unix_ms = NowUnixMs();
  JobStatusLocked(job, s);
}

void Publication::Reject(const std::string& request_id, const Status& why) {
  bus::DesignStatus s = NewStatus(request_id, DesignState::kRejected);
  s.code = static_cast<int32_t>(why.code());
  s.message = why.message();
  s.field = why.field();
  log::Warn("rejected", {{"request_id", request_id}, {"error", why.ToString()}});
  Publish(s);
  CountFinal(DesignState::kRejected);
  Retain(request_id);
}

void Publication::Finished(const JobRecord& r) {
  if (r.state == DesignState::kDone) {
    bus::DesignResult result;
    result.request_id = r.request_id;
    result.server_id = options_.server_id;
    result.plugin = r.plugin;
    result.payload_type = r.result_type;
    result.payload = r.result;
    result.finished_unix_ms = r.finished_unix_ms;
    if (Status st = publisher_->PublishResult(result); !st.ok()) {
      log::Error("publish_result_failed", {{"request_id", r.request_id}, {"error", st.ToString()}});
      return;  // not marked published: the next start tries again
    }
  }
  bus::DesignStatus s = NewStatus(r.request_id, r.state);
  s.code = r.error_code;
  s.message = r.message;
  s.field = r.field;
  s.progress = r.state == DesignState::kDone ? 1.0 : -1.0;
  s.attempt = r.attempts;
  Retain(r.request_id);  // before the status goes out: a duplicate seen after it finds it retained
  Publish(s);
  if (Status marked = store_->MarkPublished(r.request_id); !marked.ok()) {
    log::Error("mark_published_failed",
               {{"request_id", r.request_id}, {"error", marked.ToString()}});
  }
}

void Publication::CountFinal(DesignState state) {
  std::lock_guard lock(mutex_);
  handled_[state] += 1;
}

std::vector<std::pair<DesignState, int64_t>> Publication::handled() const {
  std::lock_guard lock(mutex_);
  return {handled_.begin(), handled_.end()};
}

void Publication::Retain(const std::string& request_id) {
  const int64_t now = NowUnixMs();
  std::lock_guard lock(mutex_);
  retained_[request_id] = now;
  retire_order_.emplace_back(now, request_id);
}

bool Publication::Retained(const std::string& request_id) const {
  std::lock_guard lock(mutex_);
  return retained_.count(request_id) > 0;
}

void Publication::RetireExpired() {
  std::vector<std::string> retire;
  {
    std::lock_guard lock(mutex_);
    const int64_t now = NowUnixMs();
    while (!retire_order_.empty()) {
      const auto& [at, id] = retire_order_.front();
      auto it = retained_.find(id);
      if (it == retained_.end() || it->second != at) {  // republished later: a newer entry exists
        retire_order_.pop_front();
        continue;
      }
      if (now - at < options_.result_retention.count() &&
          retained_.size() <= options_.max_retained_results) {
        break;
      }
      retire.push_back(id);
      retained_.erase(it);
      retire_order_.pop_front();
    }
  }
  for (const auto& id : retire) publisher_->Retire(id);
}

}  // namespace servotune::server
