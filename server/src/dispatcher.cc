#include "dispatcher.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "log.h"

namespace servotune::server {
namespace {

using Clock = std::chrono::steady_clock;
using bus::DesignState;

constexpr size_t kMaxRequestIdLength = 200;
constexpr size_t kMaxNameLength = 256;
// Progress from a plugin is passed on at most this often; the heartbeat covers quiet plugins.
constexpr auto kProgressThrottle = std::chrono::milliseconds(200);

std::string Join(const std::vector<PluginInfo>& plugins) {
  std::string names;
  for (const auto& p : plugins) names += (names.empty() ? "" : ", ") + p.name;
  return names.empty() ? "none" : names;
}

DesignState ToDesignState(JobState s) {
  switch (s) {
    case JobState::kAccepted:
      return DesignState::kAccepted;
    case JobState::kRunning:
      return DesignState::kRunning;
    case JobState::kDone:
      return DesignState::kDone;
    case JobState::kFailed:
      return DesignState::kFailed;
    case JobState::kCancelled:
      return DesignState::kCancelled;
    case JobState::kRejected:
      return DesignState::kRejected;
  }
  return DesignState::kFailed;
}

double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

bool IsFinished(JobState s) { return s != JobState::kAccepted && s != JobState::kRunning; }

}  // namespace

Status ValidateEnvelope(const bus::DesignRequest& r, const std::vector<PluginInfo>& plugins,
                        uint64_t max_payload_bytes, int64_t now_unix_ms) {
  if (r.request_id.empty()) return InvalidArgument("request_id", "is empty");
  if (r.request_id.size() > kMaxRequestIdLength) {
    return InvalidArgument("request_id", "is " + std::to_string(r.request_id.size()) +
                                             " characters long, more than " +
                                             std::to_string(kMaxRequestIdLength));
  }
  for (size_t i = 0; i < r.request_id.size(); ++i) {
    const unsigned char c = r.request_id[i];
    if (c <= 0x20 || c >= 0x7f) {
      return InvalidArgument("request_id", "character " + std::to_string(i) +
                                               " is not printable ASCII (spaces are not allowed)");
    }
  }
  if (r.api_version != bus::kBusApiVersion) {
    return InvalidArgument("api_version", std::to_string(r.api_version) +
                                              " is not the bus API version of this server (" +
                                              std::to_string(bus::kBusApiVersion) + ")");
  }
  if (r.client_id.size() > kMaxNameLength || r.machine_id.size() > kMaxNameLength) {
    return InvalidArgument(r.client_id.size() > kMaxNameLength ? "client_id" : "machine_id",
                           "is longer than " + std::to_string(kMaxNameLength) + " characters");
  }
  const auto plugin = std::find_if(plugins.begin(), plugins.end(),
                                   [&](const PluginInfo& p) { return p.name == r.plugin; });
  if (plugin == plugins.end()) {
    return {StatusCode::kNotFound,
            "no plugin '" + r.plugin + "' on this server (it has: " + Join(plugins) + ")",
            "plugin"};
  }
  if (r.payload_type != plugin->request_type) {
    return InvalidArgument("payload_type", "'" + r.payload_type + "' is not what plugin '" +
                                               r.plugin + "' takes (" + plugin->request_type + ")");
  }
  if (r.payload.size() > max_payload_bytes) {
    return InvalidArgument("payload", std::to_string(r.payload.size()) +
                                          " bytes is more than the server's limit of " +
                                          std::to_string(max_payload_bytes) + " bytes");
  }
  if (!r.data.empty()) {
    return InvalidArgument("data",
                           "data references are not served by this server yet; send the "
                           "data in the payload");
  }
  if (r.deadline_unix_ms != 0 && r.deadline_unix_ms <= now_unix_ms) {
    return {StatusCode::kDeadlineExceeded,
            "the deadline " + std::to_string(r.deadline_unix_ms) +
                " passed before the request "
                "arrived (now " +
                std::to_string(now_unix_ms) + ")",
            "deadline_unix_ms"};
  }
  return Status::Ok();
}

// One accepted request while it is queued or running.
struct Job {
  JobRecord record;
  uint64_t order = 0;  // arrival, for FIFO among equal priorities
  std::atomic<bool> cancel_requested{false};
  std::string cancel_reason;

  std::mutex mutex;  // guards what follows and orders this job's status publications
  bus::DesignStatus status;
  Clock::time_point last_published{};
  bool finished = false;  // the final status is out: no heartbeat after it
};

struct QueueOrder {
  bool operator()(const std::shared_ptr<Job>& a, const std::shared_ptr<Job>& b) const {
    if (a->record.priority != b->record.priority) return a->record.priority > b->record.priority;
    return a->order < b->order;
  }
};

struct Dispatcher::Impl {
  DispatcherOptions options;
  JobStore* store;
  WorkerPool* pool;
  DesignPublisher* publisher;

  // JobStore is thread-safe (one call at a time inside).

  mutable std::mutex mutex;  // guards what follows
  std::condition_variable work_ready;
  std::condition_variable tick_wakeup;
  std::set<std::shared_ptr<Job>, QueueOrder> queue;
  std::map<std::string, std::shared_ptr<Job>> active;  // queued or running
  uint64_t next_order = 0;
  int busy = 0;
  bool started = false;
  bool stopping = false;
  std::map<DesignState, int64_t> handled;
  // Requests whose final status (and result) this process published and has not retired yet.
  std::map<std::string, int64_t> retained;  // request_id -> published at
  std::deque<std::pair<int64_t, std::string>> retire_order;

  std::vector<std::thread> threads;
  std::thread ticker;

  // --- publishing
  // ---------------------------------------------------------------------------------
  bus::DesignStatus NewStatus(const std::string& id, DesignState state) const {
    bus::DesignStatus s;
    s.request_id = id;
    s.server_id = options.server_id;
    s.state = state;
    s.time_unix_ms = bus::NowUnixMs();
    return s;
  }

  void Publish(const bus::DesignStatus& s) {
    if (Status st = publisher->PublishStatus(s); !st.ok()) {
      log::Error("publish_status_failed", {{"request_id", s.request_id},
                                           {"state", bus::DesignStateName(s.state)},
                                           {"error", st.ToString()}});
    }
  }

  // Publishes the job's status `s` unless its final one is already out. Caller holds job->mutex.
  void PublishJobStatusLocked(Job* job, const bus::DesignStatus& s) {
    if (job->finished) return;
    job->status = s;
    job->last_published = Clock::now();
    Publish(s);
  }

  void Retain(const std::string& id) {
    const int64_t now = bus::NowUnixMs();
    std::lock_guard lock(mutex);
    retained[id] = now;
    retire_order.emplace_back(now, id);
  }

  void CountFinal(DesignState state) {
    std::lock_guard lock(mutex);
    handled[state] += 1;
  }

  void Reject(const std::string& id, const Status& why) {
    bus::DesignStatus s = NewStatus(id, DesignState::kRejected);
    s.code = static_cast<int32_t>(why.code());
    s.message = why.message();
    s.field = why.field();
    log::Warn("rejected", {{"request_id", id}, {"error", why.ToString()}});
    Publish(s);
    CountFinal(DesignState::kRejected);
    Retain(id);
  }

  // The final status (and result when done) of a finished record, then MarkPublished.
  void PublishFinished(const JobRecord& r) {
    const DesignState state = ToDesignState(r.state);
    if (state == DesignState::kDone) {
      bus::DesignResult result;
      result.request_id = r.request_id;
      result.server_id = options.server_id;
      result.plugin = r.plugin;
      result.payload_type = r.result_type;
      result.payload = r.result;
      result.finished_unix_ms = r.finished_unix_ms;
      if (Status st = publisher->PublishResult(result); !st.ok()) {
        log::Error("publish_result_failed",
                   {{"request_id", r.request_id}, {"error", st.ToString()}});
        return;  // not marked published: the next start tries again
      }
    }
    bus::DesignStatus s = NewStatus(r.request_id, state);
    s.code = r.error_code;
    s.message = r.message;
    s.field = r.field;
    s.progress = state == DesignState::kDone ? 1.0 : -1.0;
    s.attempt = r.attempts;
    Retain(
        r.request_id);  // before the status goes out: a duplicate seen after it finds it retained
    Publish(s);
    const Status marked = store->MarkPublished(r.request_id);
    if (!marked.ok()) {
      log::Error("mark_published_failed",
                 {{"request_id", r.request_id}, {"error", marked.ToString()}});
    }
  }

  // --- requests
  // -----------------------------------------------------------------------------------
  void AnswerDuplicate(const JobRecord& r, int64_t sent_unix_ms) {
    if (!IsFinished(r.state)) {
      std::shared_ptr<Job> job;
      {
        std::lock_guard lock(mutex);
        auto it = active.find(r.request_id);
        if (it != active.end()) job = it->second;
      }
      log::Info("duplicate", {{"request_id", r.request_id}, {"state", JobStateName(r.state)}});
      if (job) {
        std::lock_guard lock(job->mutex);
        bus::DesignStatus s = job->status;
        s.time_unix_ms = bus::NowUnixMs();
        PublishJobStatusLocked(job.get(), s);
      }
      return;
    }
    bool on_bus;
    {
      std::lock_guard lock(mutex);
      on_bus = retained.count(r.request_id) > 0;
    }
    // The durable copy on the bus already answers a request written before the answer existed.
    const bool answer_again = !on_bus || sent_unix_ms > r.finished_unix_ms;
    log::Info("duplicate", {{"request_id", r.request_id},
                            {"state", JobStateName(r.state)},
                            {"republished", answer_again}});
    if (answer_again) PublishFinished(r);
  }

  void Submit(const bus::DesignRequest& request, int64_t sent_unix_ms) {
    const std::string& id = request.request_id;
    {
      std::unique_lock lock(mutex);
      if (stopping) return;  // the request stays on the bus for the next start
      if (auto it = active.find(id); it != active.end()) {
        JobRecord r = it->second->record;
        lock.unlock();
        AnswerDuplicate(r, sent_unix_ms);
        return;
      }
    }
    Status envelope =
        ValidateEnvelope(request, pool->plugins(), options.max_payload_bytes, bus::NowUnixMs());
    size_t queued;
    {
      std::lock_guard lock(mutex);
      queued = queue.size();
    }
    if (envelope.ok() && queued >= options.max_queued) {
      envelope = {StatusCode::kUnavailable,
                  "the server's queue is full (" + std::to_string(queued) + " requests waiting)"};
    }
    if (!envelope.ok()) {
      // A known request_id is a duplicate whatever its envelope now says.
      StatusOr<std::optional<JobRecord>> known = Status::Ok();
      if (!id.empty()) known = store->Get(id);
      if (known.ok() && known->has_value()) {
        AnswerDuplicate(**known, sent_unix_ms);
      } else {
        Reject(id, envelope);
      }
      return;
    }

    JobRecord record;
    record.request_id = id;
    record.client_id = request.client_id;
    record.plugin = request.plugin;
    record.payload_type = request.payload_type;
    record.payload = request.payload;
    record.deadline_unix_ms = request.deadline_unix_ms;
    record.priority = request.priority;
    record.machine_id = request.machine_id;
    record.accepted_unix_ms = bus::NowUnixMs();
    const auto store_start = Clock::now();
    StatusOr<JobStore::AcceptOutcome> accepted = store->Accept(std::move(record));
    const double store_ms = MsSince(store_start);
    if (!accepted.ok()) {
      log::Error("accept_failed", {{"request_id", id}, {"error", accepted.status().ToString()}});
      Reject(id, {StatusCode::kInternal, "job store: " + accepted.status().message()});
      return;
    }
    if (!accepted->is_new) {
      AnswerDuplicate(accepted->record, sent_unix_ms);
      return;
    }
    log::Info("accepted", {{"request_id", id},
                           {"store_ms", store_ms},
                           {"client_id", request.client_id},
                           {"plugin", request.plugin},
                           {"payload_bytes", request.payload.size()},
                           {"priority", request.priority}});
    Enqueue(std::move(accepted->record), "accepted");
  }

  // Publishes `accepted` and queues the job (persisted already).
  void Enqueue(JobRecord record, const std::string& message) {
    auto job = std::make_shared<Job>();
    job->record = std::move(record);
    {
      std::lock_guard job_lock(job->mutex);
      bus::DesignStatus s = NewStatus(job->record.request_id, DesignState::kAccepted);
      s.message = message;
      s.attempt = job->record.attempts;
      PublishJobStatusLocked(job.get(), s);
    }
    std::lock_guard lock(mutex);
    job->order = next_order++;
    active[job->record.request_id] = job;
    queue.insert(job);
    work_ready.notify_one();
  }

  void Cancel(const bus::CancelRequest& c) {
    const std::string reason = "cancelled by " +
                               (c.client_id.empty() ? std::string("a client") : c.client_id) +
                               (c.reason.empty() ? "" : ": " + c.reason);
    std::shared_ptr<Job> queued_job;
    {
      std::lock_guard lock(mutex);
      if (stopping) return;
      auto it = active.find(c.request_id);
      if (it != active.end()) {
        std::shared_ptr<Job> job = it->second;
        job->cancel_reason = reason;
        job->cancel_requested = true;
        if (queue.erase(job) > 0) {  // not started: it ends here
          queued_job = job;
          active.erase(it);
        } else {
          log::Info("cancel_requested", {{"request_id", c.request_id}, {"client_id", c.client_id}});
          return;  // running: the worker pool sees cancelled() and stops the plugin
        }
      }
    }
    if (queued_job) {
      Finish(queued_job.get(), {StatusCode::kCancelled, reason}, {});
      return;
    }
    StatusOr<std::optional<JobRecord>> known = store->Get(c.request_id);
    if (known.ok() && known->has_value() && IsFinished((*known)->state)) {
      log::Info("cancel_after_finish", {{"request_id", c.request_id}});
      PublishFinished(**known);  // tell the canceller how it ended
    } else if (known.ok() && !known->has_value()) {
      Reject(c.request_id,
             {StatusCode::kNotFound,
              "cancel: no request '" + c.request_id + "' on server " + options.server_id,
              "request_id"});
    }
  }

  // --- running
  // ------------------------------------------------------------------------------------
  void RunThread() {
    for (;;) {
      std::shared_ptr<Job> job;
      {
        std::unique_lock lock(mutex);
        work_ready.wait(lock, [&] { return stopping || !queue.empty(); });
        if (stopping) return;
        job = *queue.begin();
        queue.erase(queue.begin());
        busy += 1;
      }
      Run(job);
      std::lock_guard lock(mutex);
      busy -= 1;
      active.erase(job->record.request_id);
    }
  }

  std::chrono::milliseconds TimeLimit(const JobRecord& r) const {
    std::chrono::milliseconds limit =
        options.plugin_timeout ? options.plugin_timeout(r.plugin) : std::chrono::minutes(10);
    if (r.deadline_unix_ms != 0) {
      limit = std::min(limit, std::chrono::milliseconds(r.deadline_unix_ms - bus::NowUnixMs()));
    }
    return limit;
  }

  void Run(const std::shared_ptr<Job>& job) {
    const std::string id = job->record.request_id;
    const std::chrono::milliseconds limit = TimeLimit(job->record);
    if (limit.count() <= 0) {
      Finish(job.get(),
             {StatusCode::kDeadlineExceeded, "the deadline passed before it could start",
              "deadline_unix_ms"},
             {});
      return;
    }
    const Status marked = store->MarkRunning(id);
    if (!marked.ok()) {
      log::Error("mark_running_failed", {{"request_id", id}, {"error", marked.ToString()}});
      Finish(job.get(), {StatusCode::kInternal, "job store: " + marked.message()}, {});
      return;
    }
    job->record.attempts += 1;
    {
      std::lock_guard lock(job->mutex);
      bus::DesignStatus s = NewStatus(id, DesignState::kRunning);
      s.progress = 0;
      s.attempt = job->record.attempts;
      s.message = job->record.attempts > 1 ? "resumed after a server restart" : "started";
      PublishJobStatusLocked(job.get(), s);
    }
    log::Info("running", {{"request_id", id},
                          {"plugin", job->record.plugin},
                          {"attempt", job->record.attempts},
                          {"time_limit_ms", static_cast<int64_t>(limit.count())}});

    const auto started = Clock::now();
    WorkOutcome outcome = pool->Run(
        job->record.plugin, job->record.payload, limit,
        [&](double progress, int64_t iteration, double objective, std::string_view message) {
          std::lock_guard lock(job->mutex);
          job->status.progress = progress;
          job->status.iteration = iteration;
          job->status.objective = objective;
          job->status.message = std::string(message);
          if (Clock::now() - job->last_published >= kProgressThrottle) {
            bus::DesignStatus s = job->status;
            s.time_unix_ms = bus::NowUnixMs();
            PublishJobStatusLocked(job.get(), s);
          }
        },
        [&] { return job->cancel_requested.load() || Stopping(); });
    const double seconds = std::chrono::duration<double>(Clock::now() - started).count();

    if (outcome.status.code() == StatusCode::kCancelled && !job->cancel_requested && Stopping()) {
      // Stopped by the server's shutdown, not by a client: it stays running in the job store and
      // the next start resumes it.
      log::Info("left_for_resume", {{"request_id", id}});
      return;
    }
    Status status = outcome.status;
    if (status.code() == StatusCode::kCancelled && job->cancel_requested) {
      status = {StatusCode::kCancelled, job->cancel_reason};
    }
    log::Write(status.ok() ? log::Level::kInfo : log::Level::kWarn, "finished",
               {{"request_id", id},
                {"plugin", job->record.plugin},
                {"state", status.ok() ? "done" : StatusCodeName(status.code())},
                {"seconds", seconds},
                {"result_bytes", outcome.result.size()},
                {"error", status.ok() ? std::string() : status.ToString()}});
    Finish(job.get(), status, std::move(outcome.result));
  }

  bool Stopping() const {
    std::lock_guard lock(mutex);
    return stopping;
  }

  // Stores the outcome, then publishes it (result first, then the final status), then marks it
  // published.
  void Finish(Job* job, const Status& status, std::string result) {
    JobRecord& r = job->record;
    r.state = status.ok()                               ? JobState::kDone
              : status.code() == StatusCode::kCancelled ? JobState::kCancelled
                                                        : JobState::kFailed;
    r.error_code = static_cast<int32_t>(status.code());
    r.message = status.message();
    r.field = status.field();
    const PluginInfo* plugin = pool->Find(r.plugin);
    r.result_type = status.ok() && plugin ? plugin->result_type : std::string();
    r.result = std::move(result);
    r.finished_unix_ms = bus::NowUnixMs();
    const auto store_start = Clock::now();
    const Status stored = store->Finish(r.request_id, r.state, r.error_code, r.message, r.field,
                                        r.result_type, r.result);
    if (!stored.ok()) {
      // Nothing is published that is not stored: the client learns the store failed instead.
      log::Error("finish_failed", {{"request_id", r.request_id}, {"error", stored.ToString()}});
      std::lock_guard lock(job->mutex);
      bus::DesignStatus s = NewStatus(r.request_id, DesignState::kFailed);
      s.code = static_cast<int32_t>(StatusCode::kInternal);
      s.message = "job store: " + stored.message();
      PublishJobStatusLocked(job, s);
      job->finished = true;
      return;
    }
    {
      std::lock_guard lock(job->mutex);
      job->finished = true;  // no heartbeat from here on
    }
    const double store_ms = MsSince(store_start);
    CountFinal(ToDesignState(r.state));
    const auto publish_start = Clock::now();
    PublishFinished(r);
    log::Debug("published", {{"request_id", r.request_id},
                             {"finish_store_ms", store_ms},
                             {"publish_ms", MsSince(publish_start)}});
    r.payload.clear();
    r.payload.shrink_to_fit();
  }

  // --- heartbeat and retention
  // --------------------------------------------------------------------
  void TickThread() {
    std::unique_lock lock(mutex);
    while (!stopping) {
      tick_wakeup.wait_for(lock, options.progress_interval / 4);
      if (stopping) break;
      std::vector<std::shared_ptr<Job>> running;
      for (const auto& [id, job] : active) {
        if (queue.count(job) == 0) running.push_back(job);
      }
      std::vector<std::string> retire;
      const int64_t now = bus::NowUnixMs();
      while (!retire_order.empty()) {
        const auto& [at, id] = retire_order.front();
        auto it = retained.find(id);
        if (it == retained.end() || it->second != at) {  // republished later: a newer entry exists
          retire_order.pop_front();
          continue;
        }
        if (now - at < options.result_retention.count() &&
            retained.size() <= options.max_retained_results) {
          break;
        }
        retire.push_back(id);
        retained.erase(it);
        retire_order.pop_front();
      }
      lock.unlock();
      for (const auto& job : running) {
        std::lock_guard job_lock(job->mutex);
        if (Clock::now() - job->last_published >= options.progress_interval) {
          bus::DesignStatus s = job->status;
          s.time_unix_ms = bus::NowUnixMs();
          PublishJobStatusLocked(job.get(), s);  // a quiet plugin still shows it is alive
        }
      }
      for (const auto& id : retire) publisher->Retire(id);
      lock.lock();
    }
  }
};

Dispatcher::Dispatcher(DispatcherOptions options, JobStore* store, WorkerPool* pool,
                       DesignPublisher* publisher)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->store = store;
  impl_->pool = pool;
  impl_->publisher = publisher;
}

Dispatcher::~Dispatcher() { Stop(); }

Status Dispatcher::Start() {
  Impl& d = *impl_;
  StatusOr<std::vector<JobRecord>> unpublished = d.store->Unpublished();
  StatusOr<std::vector<JobRecord>> unfinished = d.store->Unfinished();
  if (!unpublished.ok()) return unpublished.status();
  if (!unfinished.ok()) return unfinished.status();
  for (const JobRecord& r : *unpublished) {
    log::Info("publishing_after_restart",
              {{"request_id", r.request_id}, {"state", JobStateName(r.state)}});
    d.PublishFinished(r);
  }
  for (JobRecord& r : *unfinished) {
    log::Info("resuming", {{"request_id", r.request_id},
                           {"plugin", r.plugin},
                           {"state", JobStateName(r.state)},
                           {"attempts", r.attempts}});
    d.Enqueue(std::move(r), "resumed after a server restart");
  }
  std::lock_guard lock(d.mutex);
  if (d.started) return Status::Ok();
  d.started = true;
  for (int i = 0; i < std::max(1, d.options.threads); ++i) {
    d.threads.emplace_back([&d] { d.RunThread(); });
  }
  d.ticker = std::thread([&d] { d.TickThread(); });
  return Status::Ok();
}

void Dispatcher::Submit(const bus::DesignRequest& request, int64_t sent_unix_ms) {
  impl_->Submit(request, sent_unix_ms);
}

void Dispatcher::Cancel(const bus::CancelRequest& cancel) { impl_->Cancel(cancel); }

void Dispatcher::Stop() {
  Impl& d = *impl_;
  {
    std::lock_guard lock(d.mutex);
    d.stopping = true;
    d.work_ready.notify_all();
    d.tick_wakeup.notify_all();
  }
  for (auto& t : d.threads) {
    if (t.joinable()) t.join();
  }
  d.threads.clear();
  if (d.ticker.joinable()) d.ticker.join();
}

Dispatcher::Load Dispatcher::load() const {
  std::lock_guard lock(impl_->mutex);
  Load l;
  l.workers = std::max(1, impl_->options.threads);
  l.busy = impl_->busy;
  l.queued = static_cast<int>(impl_->queue.size());
  l.handled.assign(impl_->handled.begin(), impl_->handled.end());
  return l;
}

}  // namespace servotune::server
