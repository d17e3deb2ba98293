#include "worker_pool.h"

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "worker_process.h"

namespace servotune::server {

namespace {
// How often a Run waiting for a free worker looks at its cancel flag and deadline.
constexpr std::chrono::milliseconds kAcquireTick{20};
}  // namespace

struct WorkerPool::Impl {
  enum class SlotState { kIdle, kBusy, kDead, kSpawning };
  struct Slot {
    SlotState state = SlotState::kDead;
    WorkerProcess process;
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

  StatusOr<WorkerProcess> Spawn(protocol::Hello* hello) const {
    return WorkerProcess::Spawn(options.worker_executable, options.plugin_dir, hello);
  }

  // Replaces a slot's dead worker (called without the lock, by the slot's holder).
  Status Respawn(Slot& slot) {
    protocol::Hello hello;
    auto process = Spawn(&hello);
    if (!process.ok()) {
      Log("worker respawn failed: " + process.status().message());
      return process.status();
    }
    slot.process = std::move(*process);
    Log("worker " + std::to_string(slot.process.pid()) + " started");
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
        *why = Unavailable("the worker pool is stopping");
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
      slot_changed.wait_until(lock, std::min(deadline, Clock::now() + kAcquireTick));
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

  // One attempt on the slot's worker, respawning it first if it died while idle.
  WorkerAttempt RunOnce(Slot& slot, const WorkerRequest& request) {
    WorkerProcess& p = slot.process;
    if (p.alive() && p.HasEnded()) {
      Log("worker " + std::to_string(p.pid()) + " " + DescribeExit(p.Reap()) +
          " while idle; replacing it");
    }
    if (!p.alive()) {
      if (Status st = Respawn(slot); !st.ok()) return {{st, {}}, false};
    }
    return RunOnWorker(&p, request);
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
    // On failure ~WorkerPool stops the ones already started.
    ASSIGN_OR_RETURN(slot->process, s.Spawn(&hello));
    slot->state = Impl::SlotState::kIdle;
    if (i == 0) {
      s.plugins = std::move(hello.plugins);
      s.refused = std::move(hello.refused);
      for (const auto& [path, reason] : s.refused) {
        s.Log("plugin library " + path + " refused: " + reason);
      }
    }
    s.Log("worker " + std::to_string(slot->process.pid()) + " started");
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
    if (slot->process.alive()) slot->process.CloseInput();
  }
  for (auto& slot : s.slots) {
    if (slot->process.alive()) slot->process.Reap();
  }
}

int WorkerPool::size() const { return impl_->options.workers; }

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
    return {NotFound("plugin", "no plugin named '" + plugin + "'"), {}};
  }
  Impl& s = *impl_;
  const auto deadline = timeout.count() > 0 ? Clock::now() + timeout : Clock::time_point::max();
  Status why;
  Impl::Slot* slot = s.Acquire(plugin, deadline, cancelled, &why);
  if (slot == nullptr) return {why, {}};
  WorkerRequest run{s.next_job.fetch_add(1), plugin,   request,   deadline,     timeout,
                    s.options.cancel_grace,  progress, cancelled, s.options.log};
  WorkerAttempt attempt = s.RunOnce(*slot, run);
  if (attempt.retry) {
    // Once: a worker that dies twice before starting anything is a problem to report.
    run.job = s.next_job.fetch_add(1);
    attempt = s.RunOnce(*slot, run);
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
    if (s->state == Impl::SlotState::kIdle) pids.push_back(s->process.pid());
  }
  return pids;
}

}  // namespace servotune::server
