// servotune-worker --plugin-dir DIR: the process that runs plugin code for the server (DESIGN.md
// §6).
//
// The server starts it with its stdin and stdout as pipes (server/src/worker_protocol.h). It loads
// every plugin in DIR, says hello with what it loaded and what it refused, then runs one request at
// a time. Progress reports are forwarded at most 20 times a second; the latest report is always
// sent within 50 ms, so a plugin that reports once a second is forwarded once a second. A cancel
// frame, read by a second thread while the plugin runs, turns the plugin's cancel token true. When
// the server goes away (stdin closes) the worker exits at once, even mid-plugin.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "servotune/sdk/clock.h"
#include "servotune/sdk/log.h"
#include "servotune/sdk/memory.h"
#include "servotune/sdk/plugin_loader.h"
#include "worker_protocol.h"

namespace servotune::worker {
namespace {

namespace protocol = server::protocol;

// Progress frames go out at most this often.
constexpr auto kProgressInterval = std::chrono::milliseconds(50);

// Logged (one JSON line on stderr, shared with the server) and the worker ends; the server sees
// the exit code and replaces it.
[[noreturn]] void Fatal(const std::string& message) {
  log::Error("worker_failed", {{"component", "servotune-worker"},
                               {"pid", static_cast<int>(getpid())},
                               {"message", message}});
  _exit(1);
}

// Everything written to the server goes through here: the plugin thread (progress, result) and the
// progress flusher both write.
class Output {
 public:
  explicit Output(int fd) : fd_(fd) {}
  void Write(protocol::FrameType type, std::initializer_list<std::string_view> parts) {
    std::lock_guard<std::mutex> lock(mu_);
    Status st = protocol::WriteFrame(fd_, type, parts);
    // The server is gone or the pipe is broken: nothing left to do for it.
    if (!st.ok()) Fatal("cannot write to the server: " + st.message());
  }

 private:
  int fd_;
  std::mutex mu_;
};

// Rate-limits progress: a report goes out at once if the last one left >= kProgressInterval ago;
// otherwise it is held and the flusher thread sends the latest held report when the interval ends.
class ProgressForwarder {
 public:
  explicit ProgressForwarder(Output* out) : out_(out), flusher_([this] { FlushLoop(); }) {}
  ~ProgressForwarder() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    flusher_.join();
  }

  void BeginJob(uint64_t job) {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = job;
    held_.reset();
    last_sent_ = Clock::time_point();
  }
  // Called before the result goes out: a held report of a finished job is dropped.
  void EndJob() {
    std::lock_guard<std::mutex> lock(mu_);
    job_ = 0;
    held_.reset();
  }

  void Report(double progress, int64_t iteration, double objective, std::string_view message) {
    std::lock_guard<std::mutex> lock(mu_);
    if (job_ == 0) return;
    held_ = protocol::Progress{job_, progress, iteration, objective, std::string(message)};
    if (Clock::now() - last_sent_ >= kProgressInterval) {
      SendHeldLocked();
    } else {
      cv_.notify_all();
    }
  }

 private:
  void SendHeldLocked() {
    out_->Write(protocol::FrameType::kProgress, {protocol::EncodeProgress(*held_)});
    held_.reset();
    last_sent_ = Clock::now();
  }

  void FlushLoop() {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      if (!held_) {
        cv_.wait(lock);
        continue;
      }
      const auto due = last_sent_ + kProgressInterval;
      if (Clock::now() < due) {
        cv_.wait_until(lock, due);
        continue;
      }
      SendHeldLocked();
    }
  }

  Output* out_;
  std::mutex mu_;
  std::condition_variable cv_;
  uint64_t job_ = 0;
  std::optional<protocol::Progress> held_;
  Clock::time_point last_sent_;
  bool stop_ = false;
  std::thread flusher_;  // last: starts after the members it uses
};

// Requests handed from the reader thread to the plugin thread, one at a time.
class Mailbox {
 public:
  void Put(protocol::Frame frame) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      request_ = std::move(frame);
    }
    cv_.notify_one();
  }
  protocol::Frame Take() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return request_.has_value(); });
    protocol::Frame frame = std::move(*request_);
    request_.reset();
    return frame;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<protocol::Frame> request_;
};

int Main(int argc, char** argv) {
  std::string plugin_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--plugin-dir" && i + 1 < argc) {
      plugin_dir = argv[++i];
    } else if (arg.rfind("--plugin-dir=", 0) == 0) {
      plugin_dir = arg.substr(std::strlen("--plugin-dir="));
    } else {
      std::fprintf(stderr,
                   "usage: servotune-worker --plugin-dir DIR\n"
                   "Started by servotuned with the worker protocol on stdin/stdout; not for "
                   "interactive use.\n");
      return 2;
    }
  }
  if (plugin_dir.empty()) plugin_dir = plugin::DefaultPluginDirectory();

  // The protocol moves off fds 0 and 1, which then point at /dev/null and stderr: a plugin that
  // prints to stdout (or reads stdin) cannot corrupt the frames.
  const int in = fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 3);
  const int out = fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3);
  if (in < 0 || out < 0)
    Fatal(std::string("cannot duplicate the protocol pipes: ") + strerror(errno));
  const int devnull = open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (devnull < 0 || dup2(devnull, STDIN_FILENO) < 0 || dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
    Fatal(std::string("cannot redirect stdin/stdout: ") + strerror(errno));
  }
  close(devnull);
  // A write to a server that is gone fails with EPIPE (and the worker exits) instead of a signal.
  signal(SIGPIPE, SIG_IGN);

  Output output(out);
  const plugin::PluginSet plugins = plugin::LoadPluginDirectory(plugin_dir);
  protocol::Hello hello;
  for (const auto& [name, p] : plugins.plugins) {
    hello.plugins.push_back({p->name(), p->version(), p->request_type(), p->result_type()});
  }
  for (const auto& [path, reason] : plugins.refused) {
    hello.refused.emplace_back(path, reason.message());
  }
  output.Write(protocol::FrameType::kHello, {protocol::EncodeHello(hello)});

  ProgressForwarder progress(&output);
  Mailbox mailbox;
  std::atomic<uint64_t> cancelled_job{0};

  // Reads every frame from the server: requests go to the plugin thread, cancels set the flag the
  // running plugin polls. End of stream means the server closed the pipe or died: exit now.
  std::thread reader([&] {
    protocol::FrameReader frames;
    for (;;) {
      auto frame = frames.Read(in);
      if (!frame.ok()) {
        if (frames.at_eof()) _exit(0);
        Fatal(frame.status().message());
      }
      if (!frame->has_value()) continue;  // not reached on a blocking fd
      protocol::Frame& f = **frame;
      if (f.type == protocol::FrameType::kCancel) {
        uint64_t job = 0;
        if (Status st = protocol::DecodeJob(f.body, f.type, &job); !st.ok()) Fatal(st.message());
        cancelled_job.store(job);
      } else if (f.type == protocol::FrameType::kRequest) {
        mailbox.Put(std::move(f));
      } else {
        Fatal(std::string("unexpected ") + protocol::FrameTypeName(f.type) +
              " frame from the server");
      }
    }
  });
  reader.detach();

  for (;;) {
    protocol::Frame frame = mailbox.Take();
    uint64_t job = 0;
    std::string name;
    size_t payload_offset = 0;
    if (Status st = protocol::DecodeRequest(frame.body, &job, &name, &payload_offset); !st.ok()) {
      Fatal(st.message());
    }
    const std::string_view request = std::string_view(frame.body).substr(payload_offset);
    output.Write(protocol::FrameType::kStarted, {protocol::EncodeJob(job)});

    plugin::RunOutcome outcome;
    if (const plugin::LoadedPlugin* p = plugins.Find(name); p == nullptr) {
      outcome.status = NotFound("plugin", "no plugin named '" + name + "'");
    } else {
      progress.BeginJob(job);
      outcome = p->Run(
          request,
          [&](double fraction, int64_t iteration, double objective, std::string_view message) {
            progress.Report(fraction, iteration, objective, message);
          },
          [&] { return cancelled_job.load() == job; });
      progress.EndJob();
    }
    output.Write(protocol::FrameType::kResult,
                 {protocol::EncodeResultPrefix(job, outcome.status), outcome.result});
  }
}

}  // namespace
}  // namespace servotune::worker

int main(int argc, char** argv) {
  servotune::RetainFreedMemory();  // a plugin's many solves reuse their workspaces (sdk/memory.h)
  return servotune::worker::Main(argc, argv);
}
