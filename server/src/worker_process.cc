#include "worker_process.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <string.h>
#include <sys/wait.h>

#include <algorithm>
#include <thread>
#include <utility>

extern char** environ;

namespace servotune::server {
namespace {

using std::chrono::milliseconds;

// Loading the plugin directory (Ipopt, CHOLMOD, protobuf) takes a while on a cold cache.
constexpr std::chrono::seconds kHelloTimeout{30};
// Bigger pipes than the 64 KiB default mean fewer wake-ups for multi-megabyte payloads. 1 MiB is
// the unprivileged maximum (/proc/sys/fs/pipe-max-size); failure to grow is harmless.
constexpr int kPipeBytes = 1 << 20;

std::string ErrnoText(int err) { return strerror(err); }

int WaitBlocking(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 0;
  }
  return status;
}

// The two ends of a pipe, at fd >= 3 so posix_spawn's dup2 onto 0 and 1 never collides with them.
struct Pipe {
  UniqueFd read;
  UniqueFd write;
};

StatusOr<Pipe> MakePipe() {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return Internal("pipe2: " + ErrnoText(errno));
  Pipe pipe{UniqueFd(fds[0]), UniqueFd(fds[1])};
  for (UniqueFd* end : {&pipe.read, &pipe.write}) {
    if (end->get() >= 3) continue;
    const int moved = fcntl(end->get(), F_DUPFD_CLOEXEC, 3);
    if (moved < 0) return Internal("fcntl: " + ErrnoText(errno));
    end->Reset(moved);
  }
  return pipe;
}

void SetNonBlocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

// posix_spawn, not fork: the server is multi-threaded, and only exec'ing at once is safe. The
// child gets the pipes as 0 and 1, the server's stderr as 2, and no other descriptor (sockets,
// the job store). Its signals start at their defaults and unblocked, and it gets its own process
// group so a Ctrl-C meant for the server does not kill plugin work before the server decides.
int SpawnWithPipes(const std::string& executable, const std::string& plugin_dir, int stdin_fd,
                   int stdout_fd, pid_t* pid) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, stdin_fd, STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, stdout_fd, STDOUT_FILENO);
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
  std::string exe = executable;
  std::string flag = "--plugin-dir";
  std::string dir = plugin_dir;
  char* argv[] = {exe.data(), flag.data(), dir.data(), nullptr};
  const int rc = posix_spawn(pid, exe.c_str(), &actions, &attr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  return rc;
}

}  // namespace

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

WorkerProcess::WorkerProcess(WorkerProcess&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      to_worker_(std::move(other.to_worker_)),
      from_worker_(std::move(other.from_worker_)),
      reader_(std::exchange(other.reader_, protocol::FrameReader())) {}

WorkerProcess& WorkerProcess::operator=(WorkerProcess&& other) noexcept {
  if (this != &other) {
    if (alive()) Kill();
    pid_ = std::exchange(other.pid_, -1);
    to_worker_ = std::move(other.to_worker_);
    from_worker_ = std::move(other.from_worker_);
    reader_ = std::exchange(other.reader_, protocol::FrameReader());
  }
  return *this;
}

WorkerProcess::~WorkerProcess() {
  if (alive()) Kill();
}

bool WorkerProcess::HasEnded() const {
  siginfo_t info{};
  return waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) == 0 &&
         info.si_pid == pid_;
}

int WorkerProcess::Reap(milliseconds limit) {
  const auto until = Clock::now() + limit;
  for (auto nap = milliseconds(1); !HasEnded() && Clock::now() < until;
       nap = std::min(nap * 2, milliseconds(50))) {
    std::this_thread::sleep_for(nap);
  }
  kill(-pid_, SIGKILL);
  kill(pid_, SIGKILL);  // in case the plugin moved the worker out of its group
  const int status = WaitBlocking(pid_);
  to_worker_.Reset();
  from_worker_.Reset();
  pid_ = -1;
  reader_ = protocol::FrameReader();
  return status;
}

StatusOr<WorkerProcess> WorkerProcess::Spawn(const std::string& executable,
                                             const std::string& plugin_dir,
                                             protocol::Hello* hello) {
  ASSIGN_OR_RETURN(Pipe stdin_pipe, MakePipe());
  ASSIGN_OR_RETURN(Pipe stdout_pipe, MakePipe());
  fcntl(stdin_pipe.write.get(), F_SETPIPE_SZ, kPipeBytes);
  fcntl(stdout_pipe.write.get(), F_SETPIPE_SZ, kPipeBytes);

  WorkerProcess p;
  const int rc = SpawnWithPipes(executable, plugin_dir, stdin_pipe.read.get(),
                                stdout_pipe.write.get(), &p.pid_);
  // The child's ends are the child's now (or nobody's, when it did not start).
  stdin_pipe.read.Reset();
  stdout_pipe.write.Reset();
  if (rc != 0) {
    p.pid_ = -1;
    return StatusAt(StatusCode::kInternal, "worker_executable",
                    "cannot start worker '" + executable + "': " + ErrnoText(rc));
  }
  p.to_worker_ = std::move(stdin_pipe.write);
  p.from_worker_ = std::move(stdout_pipe.read);
  SetNonBlocking(p.input());
  SetNonBlocking(p.output());

  // On every error below, `p` going away kills and reaps the worker.
  const auto until = Clock::now() + kHelloTimeout;
  for (;;) {
    auto frame = p.reader_.Read(p.output());
    if (!frame.ok()) {
      if (p.reader_.at_eof()) {
        const std::string how = DescribeExit(p.Reap());
        return StatusAt(StatusCode::kInternal, "worker_executable",
                        "worker '" + executable + "' " + how + " before saying hello");
      }
      return Internal("worker '" + executable + "': " + frame.status().message());
    }
    if (frame->has_value()) {
      const protocol::Frame& f = **frame;
      if (f.type != protocol::FrameType::kHello) {
        return Internal("worker '" + executable + "': expected hello, got " +
                        protocol::FrameTypeName(f.type));
      }
      if (Status st = protocol::DecodeHello(f.body, hello); !st.ok()) {
        return Internal("worker '" + executable + "': " + st.message());
      }
      return p;
    }
    if (Clock::now() >= until) {
      return Internal("worker '" + executable + "' did not say hello within " +
                      std::to_string(kHelloTimeout.count()) + " s");
    }
    pollfd pfd{p.output(), POLLIN, 0};
    poll(&pfd, 1, protocol::PollTimeoutMs(until));
  }
}

}  // namespace servotune::server
