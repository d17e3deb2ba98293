#include "worker_run.h"

#include <poll.h>

#include <algorithm>

namespace servotune::server {
namespace {

using std::chrono::milliseconds;

// How often a waiting run looks at its cancel flag and deadline; well inside a progress interval.
constexpr milliseconds kPollTick{20};

void Log(const WorkerRequest& r, const std::string& event) {
  if (r.log) r.log(event);
}

// The outcome when the worker was killed because the plugin did not stop within the grace.
Status KilledAfterStop(const WorkerRequest& r, StatusCode reason) {
  if (reason == StatusCode::kDeadlineExceeded) return TimeoutStatus(r.plugin, r.timeout, true);
  return {StatusCode::kCancelled,
          "cancelled by request; plugin '" + r.plugin + "' did not stop within " +
              std::to_string(r.cancel_grace.count()) + " ms and its worker was killed"};
}

// The worker's stream ended (or broke) during the run: reap it and say how it went.
WorkerAttempt WorkerEnded(WorkerProcess* p, const WorkerRequest& r, const Status& read_error,
                          bool started) {
  if (!read_error.ok() && !p->reader().at_eof()) {
    Log(r, "worker " + std::to_string(p->pid()) + ": " + read_error.message());
    p->Kill();
    return {{Internal("plugin '" + r.plugin + "': " + read_error.message()), {}}, false};
  }
  const int pid = p->pid();
  const std::string how = DescribeExit(p->Reap());
  Log(r, "worker " + std::to_string(pid) + " running plugin '" + r.plugin + "' " + how);
  if (!started) {
    return {{Internal("worker " + how + " before it started plugin '" + r.plugin + "'"), {}}, true};
  }
  return {{Internal("plugin '" + r.plugin + "' crashed: " + how), {}}, false};
}

// Reads every frame the worker has written so far. Returns the attempt's end when one came (the
// answer, or the worker's end), nullopt when the run goes on.
std::optional<WorkerAttempt> ReadFrames(WorkerProcess* p, const WorkerRequest& r,
                                        const StopControl& stop, JobFrames* frames) {
  // Looked at before reading, so every frame written before the worker ended is read first.
  // A worker that ended is noticed even if a child it forked holds its stdout open.
  const bool ended = p->HasEnded();
  for (;;) {
    auto frame = p->reader().Read(p->output());
    if (!frame.ok() || (ended && !frame->has_value())) {
      return WorkerEnded(p, r, frame.ok() ? Status::Ok() : frame.status(), frames->started());
    }
    if (!frame->has_value()) return std::nullopt;
    auto answer = frames->Handle(**frame, /*pass_progress=*/!stop.stopping());
    if (!answer.ok()) {
      Log(r, "worker " + std::to_string(p->pid()) + ": " + answer.status().message());
      p->Kill();
      return WorkerAttempt{
          {Internal("plugin '" + r.plugin + "': " + answer.status().message()), {}}, false};
    }
    if (answer->has_value()) {
      JobFrames::Answer& a = **answer;
      if (stop.reason() == StatusCode::kDeadlineExceeded) {
        return WorkerAttempt{{TimeoutStatus(r.plugin, r.timeout, false), {}}, false};
      }
      return WorkerAttempt{{std::move(a.status), std::move(a.result)}, false};
    }
  }
}

}  // namespace

StopControl::Step StopControl::Next(Clock::time_point now, const WorkCancelledFn& cancelled) {
  if (stopping()) return now >= kill_at_ ? Step::kKill : Step::kContinue;
  if (cancelled && cancelled()) {
    reason_ = StatusCode::kCancelled;
  } else if (now >= deadline_) {
    reason_ = StatusCode::kDeadlineExceeded;
  } else {
    return Step::kContinue;
  }
  kill_at_ = now + grace_;
  return Step::kSendCancel;
}

Clock::time_point StopControl::WakeBy(Clock::time_point now) const {
  return std::min(now + kPollTick, stopping() ? kill_at_ : deadline_);
}

StatusOr<std::optional<JobFrames::Answer>> JobFrames::Handle(protocol::Frame& f,
                                                             bool pass_progress) {
  switch (f.type) {
    case protocol::FrameType::kStarted: {
      uint64_t id = 0;
      RETURN_IF_ERROR(protocol::DecodeJob(f.body, f.type, &id));
      if (id == job_) started_ = true;
      return std::optional<Answer>();
    }
    case protocol::FrameType::kProgress: {
      protocol::Progress report;
      RETURN_IF_ERROR(protocol::DecodeProgress(f.body, &report));
      if (report.job == job_ && progress_ && pass_progress) {
        progress_(report.progress, report.iteration, report.objective, report.message);
      }
      return std::optional<Answer>();
    }
    case protocol::FrameType::kResult: {
      uint64_t id = 0;
      Answer answer;
      size_t offset = 0;
      RETURN_IF_ERROR(protocol::DecodeResult(f.body, &id, &answer.status, &offset));
      if (id != job_) return std::optional<Answer>();
      // The bulk bytes are the frame's tail: cut the prefix off in place.
      if (answer.status.ok()) answer.result = std::move(f.body.erase(0, offset));
      return std::optional<Answer>(std::move(answer));
    }
    default:
      return Internal(std::string("unexpected ") + protocol::FrameTypeName(f.type) + " frame");
  }
}

Status TimeoutStatus(const std::string& plugin, milliseconds timeout, bool killed) {
  return {StatusCode::kDeadlineExceeded, "plugin '" + plugin + "' ran past its timeout of " +
                                             std::to_string(timeout.count()) + " ms" +
                                             (killed ? " and its worker was killed" : "")};
}

WorkerAttempt RunOnWorker(WorkerProcess* p, const WorkerRequest& r) {
  const std::string prefix = protocol::EncodeRequestPrefix(r.job, r.plugin);
  if (Status st = protocol::WriteFrame(p->input(), protocol::FrameType::kRequest,
                                       {prefix, r.request}, r.deadline);
      !st.ok()) {
    if (st.code() == StatusCode::kDeadlineExceeded) {
      p->Kill();
      return {{TimeoutStatus(r.plugin, r.timeout, true), {}}, false};
    }
    // The worker closed its stdin before taking the request: it never ran it.
    const std::string how = DescribeExit(p->Reap());
    Log(r, "worker " + how + " before it took a request for plugin '" + r.plugin + "'");
    return {{Internal("worker " + how + " before it started plugin '" + r.plugin + "'"), {}}, true};
  }

  StopControl stop(r.deadline, r.cancel_grace);
  JobFrames frames(r.job, r.progress);
  for (;;) {
    switch (stop.Next(Clock::now(), r.cancelled)) {
      case StopControl::Step::kContinue:
        break;
      case StopControl::Step::kSendCancel:
        // A failure here shows up as the worker's end of stream below.
        protocol::WriteFrame(p->input(), protocol::FrameType::kCancel, {protocol::EncodeJob(r.job)},
                             stop.kill_at());
        break;
      case StopControl::Step::kKill:
        Log(r, "worker " + std::to_string(p->pid()) + " killed: plugin '" + r.plugin +
                   "' did not return within " + std::to_string(r.cancel_grace.count()) +
                   " ms of its " +
                   (stop.reason() == StatusCode::kCancelled ? "cancel" : "timeout"));
        p->Kill();
        return {{KilledAfterStop(r, stop.reason()), {}}, false};
    }
    if (std::optional<WorkerAttempt> end = ReadFrames(p, r, stop, &frames)) return std::move(*end);
    pollfd pfd{p->output(), POLLIN, 0};
    poll(&pfd, 1, protocol::PollTimeoutMs(stop.WakeBy(Clock::now())));
  }
}

}  // namespace servotune::server
