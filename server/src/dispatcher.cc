#include "dispatcher.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>

#include "heartbeat.h"
#include "job_queue.h"
#include "servotune/sdk/clock.h"
#include "servotune/sdk/log.h"

namespace servotune::server {
namespace {

using bus::DesignState;

// Progress from a plugin is passed on at most this often; the heartbeat covers quiet plugins.
constexpr auto kProgressThrottle = std::chrono::milliseconds(200);

PublicationOptions ForPublication(const DispatcherOptions& o) {
  return {o.server_id, o.result_retention, o.max_retained_results};
}

JobRecord NewRecord(const bus::DesignRequest& request) {
  JobRecord record;
  record.request_id = request.request_id;
  record.client_id = request.client_id;
  record.plugin = request.plugin;
  record.payload_type = request.payload_type;
  record.payload = request.payload;
  record.deadline_unix_ms = request.deadline_unix_ms;
  record.priority = request.priority;
  record.machine_id = request.machine_id;
  record.accepted_unix_ms = NowUnixMs();
  return record;
}

DesignState FinalState(const Status& status) {
  if (status.ok()) return DesignState::kDone;
  return status.code() == StatusCode::kCancelled ? DesignState::kCancelled : DesignState::kFailed;
}

}  // namespace

struct Dispatcher::Impl {
  Impl(DispatcherOptions o, JobStore* s, WorkerPool* p, DesignPublisher* publisher)
      : options(std::move(o)),
        store(s),
        pool(p),
        publication(ForPublication(options), publisher, s),
        heartbeat(options.progress_interval, &jobs, &publication) {}

  const DispatcherOptions options;
  JobStore* const store;  // thread-safe (one call at a time inside)
  WorkerPool* const pool;
  Publication publication;
  JobQueue jobs;
  Heartbeat heartbeat;

  std::atomic<bool> stopping{false};
  std::mutex threads_mutex;  // guards what follows
  bool started = false;
  std::vector<std::thread> threads;

  // --- requests --------------------------------------------------------------------------------
  void AnswerDuplicate(const JobRecord& r, int64_t sent_unix_ms);
  void Submit(const bus::DesignRequest& request, int64_t sent_unix_ms);
  Status CheckEnvelope(const bus::DesignRequest& request) const;
  void Enqueue(JobRecord record, const std::string& message);
  void Cancel(const bus::CancelRequest& c);

  // --- running ---------------------------------------------------------------------------------
  void RunThread();
  std::chrono::milliseconds TimeLimit(const JobRecord& r) const;
  void Run(const std::shared_ptr<Job>& job);
  void ReportProgress(Job* job, double progress, int64_t iteration, double objective,
                      std::string_view message);
  void Finish(Job* job, const Status& status, std::string result);
};

void Dispatcher::Impl::AnswerDuplicate(const JobRecord& r, int64_t sent_unix_ms) {
  if (!bus::IsFinal(r.state)) {
    std::shared_ptr<Job> job = jobs.Find(r.request_id);
    log::Info("duplicate",
              {{"request_id", r.request_id}, {"state", bus::DesignStateName(r.state)}});
    if (job) {
      std::lock_guard lock(job->mutex);
      bus::DesignStatus s = job->status;
      s.time_unix_ms = NowUnixMs();
      publication.JobStatusLocked(job.get(), s);
    }
    return;
  }
  // The durable copy on the bus already answers a request written before the answer existed.
  const bool answer_again =
      !publication.Retained(r.request_id) || sent_unix_ms > r.finished_unix_ms;
  log::Info("duplicate", {{"request_id", r.request_id},
                          {"state", bus::DesignStateName(r.state)},
                          {"republished", answer_again}});
  if (answer_again) publication.Finished(r);
}

Status Dispatcher::Impl::CheckEnvelope(const bus::DesignRequest& request) const {
  RETURN_IF_ERROR(
      ValidateEnvelope(request, pool->plugins(), options.max_payload_bytes, NowUnixMs()));
  if (const size_t queued = jobs.queued(); queued >= options.max_queued) {
    return Unavailable("the server's queue is full (" + std::to_string(queued) +
                       " requests waiting)");
  }
  return Status::Ok();
}

void Dispatcher::Impl::Submit(const bus::DesignRequest& request, int64_t sent_unix_ms) {
  const std::string& id = request.request_id;
  if (stopping) return;  // the request stays on the bus for the next start
  if (std::shared_ptr<Job> active = jobs.Find(id)) {
    const JobRecord record = active->record;
    AnswerDuplicate(record, sent_unix_ms);
    return;
  }
  if (Status envelope = CheckEnvelope(request); !envelope.ok()) {
    // A known request_id is a duplicate whatever its envelope now says.
    StatusOr<std::optional<JobRecord>> known = Status::Ok();
    if (!id.empty()) known = store->Get(id);
    if (known.ok() && known->has_value()) {
      AnswerDuplicate(**known, sent_unix_ms);
    } else {
      publication.Reject(id, envelope);
    }
    return;
  }
  const auto store_start = Clock::now();
  StatusOr<JobStore::AcceptOutcome> accepted = store->Accept(NewRecord(request));
  const double store_ms = MillisecondsSince(store_start);
  if (!accepted.ok()) {
    log::Error("accept_failed", {{"request_id", id}, {"error", accepted.status().ToString()}});
    publication.Reject(id, Internal("job store: " + accepted.status().message()));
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
void Dispatcher::Impl::Enqueue(JobRecord record, const std::string& message) {
  auto job = std::make_shared<Job>();
  job->record = std::move(record);
  {
    std::lock_guard job_lock(job->mutex);
    bus::DesignStatus s = publication.NewStatus(job->record.request_id, DesignState::kAccepted);
    s.message = message;
    s.attempt = job->record.attempts;
    publication.JobStatusLocked(job.get(), s);
  }
  jobs.Push(std::move(job));
}

void Dispatcher::Impl::Cancel(const bus::CancelRequest& c) {
  if (stopping) return;
  const std::string reason = "cancelled by " +
                             (c.client_id.empty() ? std::string("a client") : c.client_id) +
                             (c.reason.empty() ? "" : ": " + c.reason);
  if (std::shared_ptr<Job> job = jobs.Find(c.request_id)) {
    {
      std::lock_guard lock(job->mutex);
      job->cancel_reason = reason;
    }
    job->cancel_requested = true;
    if (jobs.RemoveIfQueued(job)) {  // not started: it ends here
      Finish(job.get(), {StatusCode::kCancelled, reason}, {});
    } else {  // running: the worker pool sees cancelled() and stops the plugin
      log::Info("cancel_requested", {{"request_id", c.request_id}, {"client_id", c.client_id}});
    }
    return;
  }
  StatusOr<std::optional<JobRecord>> known = store->Get(c.request_id);
  if (known.ok() && known->has_value() && bus::IsFinal((*known)->state)) {
    log::Info("cancel_after_finish", {{"request_id", c.request_id}});
    publication.Finished(**known);  // tell the canceller how it ended
  } else if (known.ok() && !known->has_value()) {
    publication.Reject(c.request_id,
                       NotFound("request_id", "cancel: no request '" + c.request_id +
                                                  "' on server " + options.server_id));
  }
}

void Dispatcher::Impl::RunThread() {
  while (std::shared_ptr<Job> job = jobs.Pop()) {
    Run(job);
    jobs.Done(*job);
  }
}

std::chrono::milliseconds Dispatcher::Impl::TimeLimit(const JobRecord& r) const {
  std::chrono::milliseconds limit =
      options.plugin_timeout ? options.plugin_timeout(r.plugin) : std::chrono::minutes(10);
  if (r.deadline_unix_ms != 0) {
    limit = std::min(limit, std::chrono::milliseconds(r.deadline_unix_ms - NowUnixMs()));
  }
  return limit;
}

void Dispatcher::Impl::ReportProgress(Job* job, double progress, int64_t iteration,
                                      double objective, std::string_view message) {
  std::lock_guard lock(job->mutex);
  job->status.progress = progress;
  job->status.iteration = iteration;
  job->status.objective = objective;
  job->status.message = std::string(message);
  if (Clock::now() - job->last_published >= kProgressThrottle) {
    bus::DesignStatus s = job->status;
    s.time_unix_ms = NowUnixMs();
    publication.JobStatusLocked(job, s);
  }
}

void Dispatcher::Impl::Run(const std::shared_ptr<Job>& job) {
  const std::string id = job->record.request_id;
  const std::chrono::milliseconds limit = TimeLimit(job->record);
  if (limit.count() <= 0) {
    Finish(job.get(),
           StatusAt(StatusCode::kDeadlineExceeded, "deadline_unix_ms",
                    "the deadline passed before it could start"),
           {});
    return;
  }
  if (Status marked = store->MarkRunning(id); !marked.ok()) {
    log::Error("mark_running_failed", {{"request_id", id}, {"error", marked.ToString()}});
    Finish(job.get(), Internal("job store: " + marked.message()), {});
    return;
  }
  job->record.attempts += 1;
  {
    std::lock_guard lock(job->mutex);
    bus::DesignStatus s = publication.NewStatus(id, DesignState::kRunning);
    s.progress = 0;
    s.attempt = job->record.attempts;
    s.message = job->record.attempts > 1 ? "resumed after a server restart" : "started";
    publication.JobStatusLocked(job.get(), s);
  }
  log::Info("running", {{"request_id", id},
                        {"plugin", job->record.plugin},
                        {"attempt", job->record.attempts},
                        {"time_limit_ms", static_cast<int64_t>(limit.count())}});

  const auto started = Clock::now();
  WorkOutcome outcome = pool->Run(
      job->record.plugin, job->record.payload, limit,
      [&](double progress, int64_t iteration, double objective, std::string_view message) {
        ReportProgress(job.get(), progress, iteration, objective, message);
      },
      [&] { return job->cancel_requested.load() || stopping.load(); });
  const double seconds = Seconds(started);

  if (outcome.status.code() == StatusCode::kCancelled && !job->cancel_requested && stopping) {
    // Stopped by the server's shutdown, not by a client: it stays running in the job store and
    // the next start resumes it.
    log::Info("left_for_resume", {{"request_id", id}});
    return;
  }
  Status status = outcome.status;
  if (status.code() == StatusCode::kCancelled && job->cancel_requested) {
    std::lock_guard lock(job->mutex);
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

// Stores the outcome, then publishes it (result first, then the final status), then marks it
// published.
void Dispatcher::Impl::Finish(Job* job, const Status& status, std::string result) {
  JobRecord& r = job->record;
  const PluginInfo* plugin = pool->Find(r.plugin);
  r.state = FinalState(status);
  r.error_code = static_cast<int32_t>(status.code());
  r.message = status.message();
  r.field = status.field();
  r.result_type = status.ok() && plugin ? plugin->result_type : std::string();
  r.result = std::move(result);
  r.finished_unix_ms = NowUnixMs();
  const auto store_start = Clock::now();
  const Status stored = store->Finish(r.request_id, {r.state, status, r.result_type, r.result});
  if (!stored.ok()) {
    // Nothing is published that is not stored: the client learns the store failed instead.
    log::Error("finish_failed", {{"request_id", r.request_id}, {"error", stored.ToString()}});
    std::lock_guard lock(job->mutex);
    bus::DesignStatus s = publication.NewStatus(r.request_id, DesignState::kFailed);
    s.code = static_cast<int32_t>(StatusCode::kInternal);
    s.message = "job store: " + stored.message();
    publication.JobStatusLocked(job, s);
    job->finished = true;
    return;
  }
  {
    std::lock_guard lock(job->mutex);
    job->finished = true;  // no heartbeat from here on
  }
  const double store_ms = MillisecondsSince(store_start);
  publication.CountFinal(r.state);
  const auto publish_start = Clock::now();
  publication.Finished(r);
  log::Debug("published", {{"request_id", r.request_id},
                           {"finish_store_ms", store_ms},
                           {"publish_ms", MillisecondsSince(publish_start)}});
  r.payload.clear();
  r.payload.shrink_to_fit();
}

Dispatcher::Dispatcher(DispatcherOptions options, JobStore* store, WorkerPool* pool,
                       DesignPublisher* publisher)
    : impl_(std::make_unique<Impl>(std::move(options), store, pool, publisher)) {}

Dispatcher::~Dispatcher() { Stop(); }

Status Dispatcher::Start() {
  Impl& d = *impl_;
  ASSIGN_OR_RETURN(std::vector<JobRecord> unpublished, d.store->Unpublished());
  ASSIGN_OR_RETURN(std::vector<JobRecord> unfinished, d.store->Unfinished());
  for (const JobRecord& r : unpublished) {
    log::Info("publishing_after_restart",
              {{"request_id", r.request_id}, {"state", bus::DesignStateName(r.state)}});
    d.publication.Finished(r);
  }
  for (JobRecord& r : unfinished) {
    log::Info("resuming", {{"request_id", r.request_id},
                           {"plugin", r.plugin},
                           {"state", bus::DesignStateName(r.state)},
                           {"attempts", r.attempts}});
    d.Enqueue(std::move(r), "resumed after a server restart");
  }
  std::lock_guard lock(d.threads_mutex);
  if (d.started) return Status::Ok();
  d.started = true;
  for (int i = 0; i < d.pool->size(); ++i) d.threads.emplace_back([&d] { d.RunThread(); });
  d.heartbeat.Start();
  return Status::Ok();
}

void Dispatcher::Submit(const bus::DesignRequest& request, int64_t sent_unix_ms) {
  impl_->Submit(request, sent_unix_ms);
}

void Dispatcher::Cancel(const bus::CancelRequest& cancel) { impl_->Cancel(cancel); }

void Dispatcher::Stop() {
  Impl& d = *impl_;
  d.stopping = true;
  d.jobs.Close();
  d.heartbeat.Stop();
  std::lock_guard lock(d.threads_mutex);
  for (auto& t : d.threads) {
    if (t.joinable()) t.join();
  }
  d.threads.clear();
}

Dispatcher::Load Dispatcher::load() const {
  Load l;
  l.workers = impl_->pool->size();
  l.busy = impl_->jobs.running();
  l.queued = static_cast<int>(impl_->jobs.queued());
  l.handled = impl_->publication.handled();
  return l;
}

}  // namespace servotune::server
