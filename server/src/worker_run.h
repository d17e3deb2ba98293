// One request on one worker process (worker_pool.h): the request frame goes out, then the
// worker's frames are read until its result comes, the worker ends, or a cancel or the deadline
// gives up on it. Two concerns kept apart:
//   StopControl  the cancel/deadline state machine: when to ask the plugin to stop (a cancel
//                frame), and when the grace for that is over and the worker is killed;
//   JobFrames    what the worker's frames say about the job: started, progress, result.
// RunOnWorker is the loop that joins them.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "servotune/sdk/status.h"
#include "worker_process.h"
#include "worker_protocol.h"

namespace servotune::server {

struct WorkOutcome {
  // ok; the plugin's error; INTERNAL "plugin 'x' crashed: SIGSEGV (signal 11)" (or "... crashed:
  // exited with code 3"); DEADLINE_EXCEEDED; CANCELLED. After a cancel the plugin's own answer is
  // kept if it comes within the grace (normally CANCELLED; its result if it had just finished);
  // after the timeout the outcome is DEADLINE_EXCEEDED whatever the plugin answers.
  Status status;
  std::string result;  // result bytes when ok
};

using WorkProgressFn =
    std::function<void(double progress, int64_t iteration, double objective, std::string_view msg)>;
using WorkCancelledFn = std::function<bool()>;

class StopControl {
 public:
  enum class Step {
    kContinue,
    kSendCancel,  // ask the plugin to stop: a cancel frame, written by kill_at() at the latest
    kKill,        // the grace is over: kill the worker
  };

  StopControl(Clock::time_point deadline, std::chrono::milliseconds grace)
      : deadline_(deadline), grace_(grace) {}

  // Called every time round the run loop. `cancelled` is polled until the plugin was asked to
  // stop.
  Step Next(Clock::time_point now, const WorkCancelledFn& cancelled);
  // Why the plugin was asked to stop: kOk (it was not), kCancelled or kDeadlineExceeded.
  StatusCode reason() const { return reason_; }
  bool stopping() const { return reason_ != StatusCode::kOk; }
  Clock::time_point kill_at() const { return kill_at_; }
  // The latest time the loop should look again (the next deadline or kill time).
  Clock::time_point WakeBy(Clock::time_point now) const;

 private:
  const Clock::time_point deadline_;
  const std::chrono::milliseconds grace_;
  StatusCode reason_ = StatusCode::kOk;
  Clock::time_point kill_at_{};
};

class JobFrames {
 public:
  // The plugin's answer, from the result frame: its status and (when ok) the result bytes.
  struct Answer {
    Status status;
    std::string result;
  };

  JobFrames(uint64_t job, WorkProgressFn progress) : job_(job), progress_(std::move(progress)) {}

  // One frame from the worker. Returns the answer when `frame` is this job's result; nullopt for
  // `started`, progress (passed on when `pass_progress`) and frames of an earlier job; kInternal
  // for a malformed frame or one a worker must not send.
  StatusOr<std::optional<Answer>> Handle(protocol::Frame& frame, bool pass_progress);
  // The worker has said `started` for this job: the plugin has the request.
  bool started() const { return started_; }

 private:
  const uint64_t job_;
  const WorkProgressFn progress_;
  bool started_ = false;
};

struct WorkerRequest {
  uint64_t job = 0;  // the id the frames carry
  std::string plugin;
  std::string_view request;
  Clock::time_point deadline = Clock::time_point::max();
  std::chrono::milliseconds timeout{0};  // for messages: what `deadline` came from
  std::chrono::milliseconds cancel_grace{500};
  WorkProgressFn progress;
  WorkCancelledFn cancelled;
  std::function<void(const std::string& event)> log;  // worker lifecycle events, may be empty
};

struct WorkerAttempt {
  WorkOutcome outcome;
  // The worker ended before it started the plugin, so the request can go to a fresh worker
  // without running twice.
  bool retry = false;
};

// Runs `request` on the live `worker`; returns when it is answered or given up. A worker that ends
// or misbehaves is reaped (worker->alive() is false after).
WorkerAttempt RunOnWorker(WorkerProcess* worker, const WorkerRequest& request);

// "plugin 'x' ran past its timeout of N ms[ and its worker was killed]" (kDeadlineExceeded).
Status TimeoutStatus(const std::string& plugin, std::chrono::milliseconds timeout, bool killed);

}  // namespace servotune::server
