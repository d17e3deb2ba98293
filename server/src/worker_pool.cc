#include "worker_pool.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "worker_protocol.h"

extern char** environ;

namespace servotune::server {

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// How often a waiting Run looks at its cancel flag and deadline; well inside a progress interval.
constexpr milliseconds kPollTick{20};
// Loading the plugin directory (Ipopt, CHOLMOD, protobuf) takes a while on a cold cache.
constexpr std::chrono::seconds kHelloTimeout{30};
// How long a worker whose stdin was closed may take to exit before it is killed.
constexpr milliseconds kExitWait{2000};
// Bigger pipes than the 64 KiB default mean fewer wake-ups for multi-megabyte payloads. 1 MiB is
// the unprivileged maximum (/proc/sys/fs/pipe-max-size); failure to grow is harmless.
constexpr int kPipeBytes = 1 << 20;

std::string ErrnoText(int err) { return strerror(err); }

// "SIGSEGV (signal 11)" or "exited with code 3": how a worker process ended, from waitpid.
std::string DescribeExit(int wait_status) {
  if (WIFSIGNALED(wait_status)) {
    const int sig = WTERMSIG(wait_status);
    const std::string number = "signal " + std::to_string(sig);
    const char* abbrev = sigabbrev_np(sig);  // "SEGV"
    return abbrev != nullptr ? "SIG" + std::string(abbrev) + " (" + number + ")" : number;
  }
  if (WIFEXITED(wait_status)) return "exited with code " + std::to_string(WEXITSTATUS(wait_status));
  return "ended with wait status " + std::to_string(wait_status);
}

int WaitBlocking(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 0;
  }
  return status;
}

// Pipe ends land at fd >= 3, so posix_spawn's dup2 onto 0 and 1 never collides with them.
Status MakePipe(int fds[2]) {
  if (pipe2(fds, O_CLOEXEC) != 0) return {StatusCode::kInternal, "pipe2: " + ErrnoText(errno)};
  for (int i = 0; i < 2; ++i) {
    if (fds[i] < 3) {
      const int moved = fcntl(fds[i], F_DUPFD_CLOEXEC, 3);
      close(fds[i]);
      fds[i] = moved;
      if (moved < 0) return {StatusCode::kInternal, "fcntl: " + ErrnoText(errno)};
    }
  }
  return Status::Ok();
}

void SetNonBlocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

int PollMs(Clock::time_point until) {
  const auto left = std::chrono::duration_cast<milliseconds>(until - Clock::now()).count();
  return static_cast<int>(std::clamp<int64_t>(left + 1, 0, 60'000));
}

// One servotune-worker process and the server's ends of its pipes.
struct Process {
  pid_t pid = -1;
  int to_worker = -1;    // its stdin
  int from_worker = -1;  // its stdout, non-blocking
  protocol::FrameReader reader;

  bool alive() const { return pid > 0; }

  void CloseFds() {
    if (to_worker >= 0) close(to_worker);
    if (from_worker >= 0) close(from_worker);
    to_worker = from_worker = -1;
  }

  // True once the worker has ended. It is left a zombie (WNOWAIT), so its pid and process group
  // cannot be reused before Reap kills what is left of the group.
  bool HasEnded() const {
    siginfo_t info{};
    return waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
           info.si_pid == pid;
  }

  // Waits up to `limit` for the worker to end, then kills it and everything in its process group
  // (children a plugin forked, which would otherwise hold the pipes open), reaps it and closes the
  // pipes. Returns its wait status.
  int Reap(milliseconds limit = kExitWait) {
    const auto until = Clock::now() + limit;
    for (auto nap = milliseconds(1); !HasEnded() && Clock::now() < until;
         nap = std::min(nap * 2, milliseconds(50))) {
      std::this_thread::sleep_for(nap);
    }
    kill(-pid, SIGKILL);
    kill(pid, SIGKILL);  // in case the plugin moved the worker out of its group
    const int status = WaitBlocking(pid);
    CloseFds();
    pid = -1;
    reader = protocol::FrameReader();
    return status;
  }
  void Kill() { Reap(milliseconds(0)); }
};

// Starts servotune-worker and reads its hello.
StatusOr<Process> Spawn(const WorkerPoolOptions& options, protocol::Hello* hello) {
  int stdin_pipe[2], stdout_pipe[2];
  if (Status st = MakePipe(stdin_pipe); !st.ok()) return st;
  if (Status st = MakePipe(stdout_pipe); !st.ok()) {
    close(stdin_pipe[0]);
    close(stdin_pipe[1]);
    return st;
  }
  fcntl(stdin_pipe[1], F_SETPIPE_SZ, kPipeBytes);
  fcntl(stdout_pipe[1], F_SETPIPE_SZ, kPipeBytes);

  // posix_spawn, not fork: the server is multi-threaded, and only exec'ing at once is safe. The
  // child gets the pipes as 0 and 1, the server's stderr as 2, and no other descriptor (sockets,
  // the job store). Its signals start at their defaults and unblocked, and it gets its own process
  // group so a Ctrl-C meant for the server does not kill plugin work before the server decides.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, stdin_pipe[0], STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, stdout_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclosefrom_np(&actions, 3);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  for (int sig : {SIGPIPE, SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGCHLD, SIGUSR1, SIGUSR2}) {
    sigaddset(&defaults, sig);
  }
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr,
                           POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);

  std::string exe = options.worker_executable;
  std::string flag = "--plugin-dir";
  std::string dir = options.plugin_dir;
  char* argv[] = {exe.data(), flag.data(), dir.data(), nullptr};
  Process p;
  const int rc = posix_spawn(&p.pid, exe.c_str(), &actions, &attr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(stdin_pipe[0]);
  close(stdout_pipe[1]);
  p.to_worker = stdin_pipe[1];
  p.from_worker = stdout_pipe[0];
  if (rc != 0) {
    p.pid = -1;
    p.CloseFds();
    return Status(StatusCode::kInternal, "cannot start worker '" + exe + "': " + ErrnoText(rc),
                  "worker_executable");
  }
  SetNonBlocking(p.to_worker);
  SetNonBlocking(p.from_worker);

  const auto until = Clock::now() + kHelloTimeout;
  for (;;) {
    auto frame = p.reader.Read(p.from_worker);
    if (!frame.ok()) {
      if (p.reader.at_eof()) {
        const std::string how = DescribeExit(p.Reap());
        return Status(StatusCode::kInternal, "worker '" + exe + "' " + how + " before saying hello",
                      "worker_executable");
      }
      p.Kill();
      return Status(StatusCode::kInternal, "worker '" + exe + "': " + frame.status().message());
    }
    if (frame->has_value()) {
      const protocol::Frame& f = **frame;
      Status st = f.type == protocol::FrameType::kHello
                      ? protocol::DecodeHello(f.body, hello)
                      : Status(StatusCode::kInternal, std::string("expected hello, got ") +
                                                          protocol::FrameTypeName(f.type));
      if (!st.ok()) {
        p.Kill();
        return Status(StatusCode::kInternal, "worker '" + exe + "': " + st.message());
      }
      return p;
    }
    if (Clock::now() >= until) {
      p.Kill();
      return Status(StatusCode::kInternal, "worker '" + exe + "' did not say hello within " +
                                               std::to_string(kHelloTimeout.count()) + " s");
    }
    pollfd pfd{p.from_worker, POLLIN, 0};
    poll(&pfd, 1, PollMs(until));
  }
}

}  // namespace

struct WorkerPool::Impl {
  enum class SlotState { kIdle, kBusy, kDead, kSpawning };
  struct Slot {
    SlotState state = SlotState::kDead;
    Process process;
    bool spawn_failed = false;  // the supervisor leaves it to the next Run to retry and report
  };

  WorkerPoolOptions options;
  std::vector<PluginInfo> plugins;
  std::vector<std::pair<std::string, std::string>> refused;

  mutable std::mutex mu;
  std::condition_variable slot_changed;   // a slot became idle or dead: waiting Runs look again
  std::condition_variable supervisor_cv;  // a slot died: the supervisor respawns it
  std::vector<std::unique_ptr<Slot>> slots;
  bool stopping = false;
  std::thread supervisor;
  std::atomic<uint64_t> next_job{1};

  void Log(const std::string& event) const {
    if (options.log) options.log(event);
  }

  // Replaces a slot's dead worker (called without the lock, by the slot's holder).
  Status Respawn(Slot& slot) {
    protocol::Hello hello;
    auto process = Spawn(options, &hello);
    if (!process.ok()) {
      Log("worker respawn failed: " + process.status().message());
      return process.status();
    }
    slot.process = std::move(*process);
    Log("worker " + std::to_string(slot.process.pid) + " started");
    return Status::Ok();
  }

  void SupervisorLoop() {
    std::unique_lock<std::mutex> lock(mu);
    while (!stopping) {
      Slot* dead = nullptr;
      for (auto& s : slots) {
        if (s->state == SlotState::kDead && !s->spawn_failed) {
          dead = s.get();
          break;
        }
      }
      if (dead == nullptr) {
        supervisor_cv.wait(lock);
        continue;
      }
      dead->state = SlotState::kSpawning;
      lock.unlock();
      const bool ok = Respawn(*dead).ok();
      lock.lock();
      dead->state = ok ? SlotState::kIdle : SlotState::kDead;
      dead->spawn_failed = !ok;
      slot_changed.notify_all();
    }
  }

  // Waits for a free slot (idle first, else dead, which the caller respawns). Returns nullptr with
  // `why` set when the wait ended by cancel, deadline or shutdown.
  Slot* Acquire(const std::string& plugin, Clock::time_point deadline,
                const WorkCancelledFn& cancelled, Status* why) {
    std::unique_lock<std::mutex> lock(mu);
    for (;;) {
      if (stopping) {
        *why = Status(StatusCode::kUnavailable, "the worker pool is stopping");
        return nullptr;
      }
      Slot* pick = nullptr;
      for (auto& s : slots) {
        if (s->state == SlotState::kIdle) {
          pick = s.get();
          break;
        }
        if (s->state == SlotState::kDead && pick == nullptr) pick = s.get();
      }
      if (pick != nullptr) {
        pick->state = SlotState::kBusy;
        return pick;
      }
      if (cancelled && cancelled()) {
        *why = Status(StatusCode::kCancelled, "cancelled before plugin '" + plugin + "' started");
        return nullptr;
      }
      if (Clock::now() >= deadline) {
        *why = Status(StatusCode::kDeadlineExceeded,
                      "no worker became free for plugin '" + plugin + "' before its timeout");
        return nullptr;
      }
      slot_changed.wait_until(lock, std::min(deadline, Clock::now() + kPollTick));
    }
  }

  void Release(Slot& slot) {
    {
      std::lock_guard<std::mutex> lock(mu);
      slot.state = slot.process.alive() ? SlotState::kIdle : SlotState::kDead;
      if (!slot.process.alive()) slot.spawn_failed = false;
    }
    slot_changed.notify_all();
    supervisor_cv.notify_all();
  }

  // What one attempt to run a request on a worker came to. `retry` means the worker died before it
  // started the plugin, so the request can go to a fresh worker without running twice.
  struct Attempt {
    WorkOutcome outcome;
    bool retry = false;
  };

  Attempt RunOnce(Slot& slot, const std::string& plugin, std::string_view request,
                  Clock::time_point deadline, milliseconds timeout, const WorkProgressFn& progress,
                  const WorkCancelledFn& cancelled) {
    Process& p = slot.process;
    if (p.alive() && p.HasEnded()) {
      Log("worker " + std::to_string(p.pid) + " " + DescribeExit(p.Reap()) +
          " while idle; replacing it");
    }
    if (!p.alive()) {
      if (Status st = Respawn(slot); !st.ok()) return {{st, {}}, false};
    }
    const uint64_t job = next_job.fetch_add(1);
    const std::string prefix = protocol::EncodeRequestPrefix(job, plugin);
    if (Status st = protocol::WriteFrame(p.to_worker, protocol::FrameType::kRequest,
                                         {prefix, request}, deadline);
        !st.ok()) {
      if (st.code() == StatusCode::kDeadlineExceeded) {
        p.Kill();
        return {{TimeoutStatus(plugin, timeout, true), {}}, false};
      }
      // The worker closed its stdin before taking the request: it never ran it.
      const std::string how = DescribeExit(p.Reap());
      Log("worker " + how + " before it took a request for plugin '" + plugin + "'");
      return {{Status(StatusCode::kInternal,
                      "worker " + how + " before it started plugin '" + plugin + "'"),
               {}},
              true};
    }

    bool started = false;
    bool stopping_job = false;  // a cancel frame was sent, for a cancel or the deadline
    StatusCode stop_code = StatusCode::kOk;
    Clock::time_point kill_at;
    for (;;) {
      const auto now = Clock::now();
      if (!stopping_job) {
        if (cancelled && cancelled()) {
          stop_code = StatusCode::kCancelled;
        } else if (now >= deadline) {
          stop_code = StatusCode::kDeadlineExceeded;
        }
        if (stop_code != StatusCode::kOk) {
          stopping_job = true;
          kill_at = now + options.cancel_grace;
          // A failure here shows up as the worker's end of stream below.
          protocol::WriteFrame(p.to_worker, protocol::FrameType::kCancel,
                               {protocol::EncodeJob(job)}, kill_at);
        }
      } else if (now >= kill_at) {
        Log("worker " + std::to_string(p.pid) + " killed: plugin '" + plugin +
            "' did not return within " + std::to_string(options.cancel_grace.count()) +
            " ms of its " + (stop_code == StatusCode::kCancelled ? "cancel" : "timeout"));
        p.Kill();
        const Status st =
            stop_code == StatusCode::kCancelled
                ? Status(StatusCode::kCancelled, "cancelled by request; plugin '" + plugin +
                                                     "' did not stop within " +
                                                     std::to_string(options.cancel_grace.count()) +
                                                     " ms and its worker was killed")
                : TimeoutStatus(plugin, timeout, true);
        return {{st, {}}, false};
      }

      // Looked at before reading, so every frame written before the worker ended is read first.
      // A worker that ended is noticed even if a child it forked holds its stdout open.
      const bool ended = p.HasEnded();
      for (;;) {
        auto frame = p.reader.Read(p.from_worker);
        if (!frame.ok() || (ended && !frame->has_value())) {
          if (!frame.ok() && !p.reader.at_eof()) {
            Log("worker " + std::to_string(p.pid) + ": " + frame.status().message());
            p.Kill();
            return {{Status(StatusCode::kInternal,
                            "plugin '" + plugin + "': " + frame.status().message()),
                     {}},
                    false};
          }
          const int pid = p.pid;
          const std::string how = DescribeExit(p.Reap());
          Log("worker " + std::to_string(pid) + " running plugin '" + plugin + "' " + how);
          if (!started) {
            return {{Status(StatusCode::kInternal,
                            "worker " + how + " before it started plugin '" + plugin + "'"),
                     {}},
                    true};
          }
          return {{Status(StatusCode::kInternal, "plugin '" + plugin + "' crashed: " + how), {}},
                  false};
        }
        if (!frame->has_value()) break;
        protocol::Frame& f = **frame;
        Status bad;
        switch (f.type) {
          case protocol::FrameType::kStarted: {
            uint64_t id = 0;
            bad = protocol::DecodeJob(f.body, f.type, &id);
            if (bad.ok() && id == job) started = true;
            break;
          }
          case protocol::FrameType::kProgress: {
            protocol::Progress report;
            bad = protocol::DecodeProgress(f.body, &report);
            if (bad.ok() && report.job == job && progress && !stopping_job) {
              progress(report.progress, report.iteration, report.objective, report.message);
            }
            break;
          }
          case protocol::FrameType::kResult: {
            uint64_t id = 0;
            Status status;
            size_t offset = 0;
            bad = protocol::DecodeResult(f.body, &id, &status, &offset);
            if (!bad.ok() || id != job) break;
            WorkOutcome out;
            if (stop_code == StatusCode::kDeadlineExceeded) {
              out.status = TimeoutStatus(plugin, timeout, false);
            } else {
              out.status = std::move(status);
              // The bulk bytes are the frame's tail: cut the prefix off in place.
              if (out.status.ok()) out.result = std::move(f.body.erase(0, offset));
            }
            return {std::move(out), false};
          }
          default:
            bad = Status(StatusCode::kInternal,
                         std::string("unexpected ") + protocol::FrameTypeName(f.type) + " frame");
        }
        if (!bad.ok()) {
          Log("worker " + std::to_string(p.pid) + ": " + bad.message());
          p.Kill();
          return {{Status(StatusCode::kInternal, "plugin '" + plugin + "': " + bad.message()), {}},
                  false};
        }
      }

      const auto wake = std::min(Clock::now() + kPollTick, stopping_job ? kill_at : deadline);
      pollfd pfd{p.from_worker, POLLIN, 0};
      poll(&pfd, 1, PollMs(wake));
    }
  }

  static Status TimeoutStatus(const std::string& plugin, milliseconds timeout, bool killed) {
    return {StatusCode::kDeadlineExceeded, "plugin '" + plugin + "' ran past its timeout of " +
                                               std::to_string(timeout.count()) + " ms" +
                                               (killed ? " and its worker was killed" : "")};
  }
};

StatusOr<std::unique_ptr<WorkerPool>> WorkerPool::Start(const WorkerPoolOptions& options) {
  if (options.workers < 1) {
    return InvalidArgument("workers", std::to_string(options.workers) + " is not at least 1");
  }
  if (options.worker_executable.empty()) {
    return InvalidArgument("worker_executable", "the path of servotune-worker is empty");
  }
  if (options.cancel_grace.count() < 0) {
    return InvalidArgument("cancel_grace",
                           std::to_string(options.cancel_grace.count()) + " ms is negative");
  }
  // Writing to a worker that just died must fail with EPIPE, not kill the server with SIGPIPE.
  // Only a default disposition is changed: a handler the program installed is left alone.
  struct sigaction old {};
  if (sigaction(SIGPIPE, nullptr, &old) == 0 && old.sa_handler == SIG_DFL &&
      !(old.sa_flags & SA_SIGINFO)) {
    signal(SIGPIPE, SIG_IGN);
  }

  std::unique_ptr<WorkerPool> pool(new WorkerPool());
  pool->impl_ = std::make_unique<Impl>();
  Impl& s = *pool->impl_;
  s.options = options;
  for (int i = 0; i < options.workers; ++i) {
    auto slot = std::make_unique<Impl::Slot>();
    protocol::Hello hello;
    auto process = Spawn(options, &hello);
    if (!process.ok()) return process.status();  // ~WorkerPool stops the ones already started
    slot->process = std::move(*process);
    slot->state = Impl::SlotState::kIdle;
    if (i == 0) {
      s.plugins = std::move(hello.plugins);
      s.refused = std::move(hello.refused);
      for (const auto& [path, reason] : s.refused) {
        s.Log("plugin library " + path + " refused: " + reason);
      }
    }
    s.Log("worker " + std::to_string(slot->process.pid) + " started");
    s.slots.push_back(std::move(slot));
  }
  s.supervisor = std::thread([&s] { s.SupervisorLoop(); });
  return pool;
}

WorkerPool::~WorkerPool() {
  if (!impl_) return;
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    s.stopping = true;
  }
  s.supervisor_cv.notify_all();
  s.slot_changed.notify_all();
  if (s.supervisor.joinable()) s.supervisor.join();
  // Closing a worker's stdin tells it to exit; all of them are told before any is waited for.
  for (auto& slot : s.slots) {
    if (slot->process.alive() && slot->process.to_worker >= 0) {
      close(slot->process.to_worker);
      slot->process.to_worker = -1;
    }
  }
  for (auto& slot : s.slots) {
    if (slot->process.alive()) slot->process.Reap();
  }
}

const std::vector<PluginInfo>& WorkerPool::plugins() const { return impl_->plugins; }

const std::vector<std::pair<std::string, std::string>>& WorkerPool::refused() const {
  return impl_->refused;
}

const PluginInfo* WorkerPool::Find(const std::string& plugin) const {
  for (const PluginInfo& p : impl_->plugins) {
    if (p.name == plugin) return &p;
  }
  return nullptr;
}

WorkOutcome WorkerPool::Run(const std::string& plugin, std::string_view request,
                            std::chrono::milliseconds timeout, const WorkProgressFn& progress,
                            const WorkCancelledFn& cancelled) {
  if (Find(plugin) == nullptr) {
    return {Status(StatusCode::kNotFound, "no plugin named '" + plugin + "'", "plugin"), {}};
  }
  Impl& s = *impl_;
  const auto deadline = timeout.count() > 0 ? Clock::now() + timeout : Clock::time_point::max();
  Status why;
  Impl::Slot* slot = s.Acquire(plugin, deadline, cancelled, &why);
  if (slot == nullptr) return {why, {}};
  Impl::Attempt attempt = s.RunOnce(*slot, plugin, request, deadline, timeout, progress, cancelled);
  if (attempt.retry) {
    // Once: a worker that dies twice before starting anything is a problem to report.
    attempt = s.RunOnce(*slot, plugin, request, deadline, timeout, progress, cancelled);
  }
  s.Release(*slot);
  return std::move(attempt.outcome);
}

int WorkerPool::busy() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return static_cast<int>(std::count_if(impl_->slots.begin(), impl_->slots.end(), [](auto& s) {
    return s->state == Impl::SlotState::kBusy;
  }));
}

std::vector<int> WorkerPool::idle_worker_pids() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<int> pids;
  for (const auto& s : impl_->slots) {
    if (s->state == Impl::SlotState::kIdle) pids.push_back(s->process.pid);
  }
  return pids;
}

}  // namespace servotune::server
