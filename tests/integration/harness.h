// Real processes for the integration tests: servotuned and the servotune CLI started as children,
// each test in its own temporary directory and its own DDS domain (no cross-talk between tests run
// in parallel), everything on loopback. Every child is killed and reaped when its owner goes.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace servotune::testing {

// A DDS domain id no other test process on this machine holds (a lock file per id), held until
// destruction.
class DomainLease {
 public:
  DomainLease();
  ~DomainLease();
  int id() const { return id_; }

 private:
  int id_ = -1;
  int fd_ = -1;
};

// A fresh directory under $TMPDIR, removed with its contents at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

class ChildProcess {
 public:
  // Starts argv[0] (a path) with stdout and stderr to the given files (appended).
  static std::unique_ptr<ChildProcess> Start(const std::vector<std::string>& argv,
                                             const std::string& stdout_path,
                                             const std::string& stderr_path);
  ~ChildProcess();  // SIGKILL and reap when still running

  pid_t pid() const { return pid_; }
  bool Running();
  void Signal(int signal);
  // The exit code (128 + signal when killed by one), or -1 when still running after the timeout.
  int Wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
};

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string BinDir();     // where servotuned, servotune-worker and servotune are
std::string PluginDir();  // the build's plugin directory
bool HavePlugin(const std::string& name);
std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& text);

// servotuned on its own job store in `dir`, on the domain of $SERVOTUNE_DDS_DOMAIN.
class ServerProcess {
 public:
  ServerProcess(const TempDir& dir, std::vector<std::string> extra_args = {});
  void Start();
  void Kill9();
  int Stop();  // SIGTERM, then the exit code
  bool Running() { return process_ && process_->Running(); }
  std::string Log() const { return ReadFile(log_path_); }
  const std::string& job_store() const { return job_store_; }

 private:
  std::vector<std::string> args_;
  std::string job_store_;
  std::string log_path_;
  std::unique_ptr<ChildProcess> process_;
};

// Runs the CLI to completion (killed after the timeout), capturing stdout and stderr.
CliRun RunCli(const TempDir& dir, const std::vector<std::string>& args,
              std::chrono::milliseconds timeout = std::chrono::seconds(60));
// Starts the CLI in the background; its output goes to dir/<name>.out and .err.
std::unique_ptr<ChildProcess> StartCli(const TempDir& dir, const std::string& name,
                                       const std::vector<std::string>& args);

}  // namespace servotune::testing
