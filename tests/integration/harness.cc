#include "harness.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace servotune::testing {

namespace fs = std::filesystem;

DomainLease::DomainLease() {
  const fs::path dir = fs::temp_directory_path() / "servotune-test-domains";
  fs::create_directories(dir);
  // Domain 0 is everyone's default; tests take 100..230 (the RTPS port mapping ends at 232).
  for (int id = 100; id <= 230; ++id) {
    const std::string path = (dir / (std::to_string(id) + ".lock")).string();
    const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      id_ = id;
      fd_ = fd;
      return;
    }
    close(fd);
  }
  throw std::runtime_error("no free DDS domain id for the test in 100..230");
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) close(fd_);  // releases the lock
}

TempDir::TempDir() {
  std::string pattern = (fs::temp_directory_path() / "servotune-it-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  if (std::getenv("SERVOTUNE_KEEP_TEST_DIRS") == nullptr) fs::remove_all(path_, ec);
}

std::unique_ptr<ChildProcess> ChildProcess::Start(const std::vector<std::string>& argv,
                                                  const std::string& stdout_path,
                                                  const std::string& stderr_path) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = open(stdout_path.c_str(), O_CREAT | O_WRONLY | O_APPEND, 0644);
    const int err = open(stderr_path.c_str(), O_CREAT | O_WRONLY | O_APPEND, 0644);
    if (out < 0 || err < 0) _exit(126);
    dup2(out, STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    const int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, STDIN_FILENO);
    execv(args[0], args.data());
    _exit(127);
  }
  auto p = std::unique_ptr<ChildProcess>(new ChildProcess());
  p->pid_ = pid;
  return p;
}

ChildProcess::~ChildProcess() {
  if (!reaped_ && pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
  }
}

bool ChildProcess::Running() {
  if (reaped_) return false;
  if (waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  return !reaped_;
}

void ChildProcess::Signal(int signal) {
  if (!reaped_) kill(pid_, signal);
}

int ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (Running()) {
    if (std::chrono::steady_clock::now() >= end) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (WIFEXITED(status_)) return WEXITSTATUS(status_);
  if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
  return -1;
}

std::string BinDir() { return std::string(SERVOTUNE_BINARY_DIR) + "/bin"; }
std::string PluginDir() { return SERVOTUNE_PLUGIN_DIR; }

bool HavePlugin(const std::string& name) {
  std::stringstream path(PluginDir());  // a plugin path: directories separated by ':'
  for (std::string dir; std::getline(path, dir, ':');) {
    if (fs::exists(dir + "/servotune_" + name + ".so")) return true;
  }
  return false;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

ServerProcess::ServerProcess(const TempDir& dir, std::vector<std::string> extra_args)
    : job_store_(dir.File("jobs.sqlite")), log_path_(dir.File("servotuned.log")) {
  args_ = {BinDir() + "/servotuned",
           "--job-store",
           job_store_,
           "--plugin-dir",
           PluginDir(),
           "--server-id",
           "it-server",
           "--log-level",
           "debug"};
  args_.insert(args_.end(), extra_args.begin(), extra_args.end());
}

void ServerProcess::Start() { process_ = ChildProcess::Start(args_, log_path_, log_path_); }

void ServerProcess::Kill9() {
  process_->Signal(SIGKILL);
  process_->Wait(std::chrono::seconds(10));
}

int ServerProcess::Stop() {
  process_->Signal(SIGTERM);
  return process_->Wait(std::chrono::seconds(20));
}

CliRun RunCli(const TempDir& dir, const std::vector<std::string>& args,
              std::chrono::milliseconds timeout) {
  static int counter = 0;
  const std::string name = "cli-" + std::to_string(++counter);
  auto p = StartCli(dir, name, args);
  CliRun run;
  run.exit_code = p->Wait(timeout);
  if (run.exit_code == -1) {
    p->Signal(SIGKILL);
    p->Wait(std::chrono::seconds(5));
    run.exit_code = -1;
  }
  run.out = ReadFile(dir.File(name + ".out"));
  run.err = ReadFile(dir.File(name + ".err"));
  return run;
}

std::unique_ptr<ChildProcess> StartCli(const TempDir& dir, const std::string& name,
                                       const std::vector<std::string>& args) {
  std::vector<std::string> argv = {BinDir() + "/servotune"};
  argv.insert(argv.end(), args.begin(), args.end());
  return ChildProcess::Start(argv, dir.File(name + ".out"), dir.File(name + ".err"));
}

}  // namespace servotune::testing
