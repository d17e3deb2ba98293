// One servotune-worker process (DESIGN.md §6) and the server's ends of its pipes, owned like the
// bus's DDS entities (STYLE.md "Owning resources"): move-only, and a WorkerProcess that goes away
// kills what is left of the worker's process group and reaps it, so no error path leaves a
// zombie, a stray plugin child or an open pipe behind.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>

#include "servotune/sdk/status.h"
#include "unique_fd.h"
#include "worker_protocol.h"

namespace servotune::server {

// How long a worker whose stdin was closed may take to exit before it is killed.
inline constexpr std::chrono::milliseconds kWorkerExitWait{2000};

class WorkerProcess {
 public:
  // Starts `executable --plugin-dir plugin_dir` with the protocol pipes as its stdin and stdout
  // and reads its hello into *hello. kInternal naming what went wrong (field worker_executable
  // when the executable did not start or ended before its hello).
  static StatusOr<WorkerProcess> Spawn(const std::string& executable, const std::string& plugin_dir,
                                       protocol::Hello* hello);

  WorkerProcess() = default;  // no process
  WorkerProcess(WorkerProcess&& other) noexcept;
  WorkerProcess& operator=(WorkerProcess&& other) noexcept;
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess();  // Kill() when alive

  bool alive() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  int input() const { return to_worker_.get(); }     // its stdin, non-blocking
  int output() const { return from_worker_.get(); }  // its stdout, non-blocking
  protocol::FrameReader& reader() { return reader_; }

  // True once the worker has ended. It is left a zombie (WNOWAIT), so its pid and process group
  // cannot be reused before Reap kills what is left of the group.
  bool HasEnded() const;
  // Waits up to `limit` for the worker to end, then kills it and everything in its process group
  // (children a plugin forked, which would otherwise hold the pipes open), reaps it and closes the
  // pipes. Returns its wait status; the object holds no process after.
  int Reap(std::chrono::milliseconds limit = kWorkerExitWait);
  void Kill() { Reap(std::chrono::milliseconds(0)); }
  // Closes its stdin, which tells a worker to exit.
  void CloseInput() { to_worker_.Reset(); }

 private:
  pid_t pid_ = -1;
  UniqueFd to_worker_;
  UniqueFd from_worker_;
  protocol::FrameReader reader_;
};

// "SIGSEGV (signal 11)" or "exited with code 3": how a worker process ended, from waitpid.
std::string DescribeExit(int wait_status);

}  // namespace servotune::server
