#include "headless_chromium.h"

#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "json_text.h"

extern char** environ;

namespace servotune::report {
namespace {

Status SystemError(const std::string& what) {
  return Status(StatusCode::kFailed, what + ": " + std::strerror(errno));
}

const google::protobuf::Value* Member(const google::protobuf::Struct& s, const char* name) {
  const auto it = s.fields().find(name);
  return it == s.fields().end() ? nullptr : &it->second;
}

}  // namespace

StatusOr<std::unique_ptr<HeadlessChromium>> HeadlessChromium::Start(const std::string& executable,
                                                                    double timeout_s) {
  std::string path = executable;
  if (path.empty() && std::getenv("SERVOTUNE_CHROMIUM")) path = std::getenv("SERVOTUNE_CHROMIUM");
  if (path.empty()) path = "/usr/bin/chromium";
  if (::access(path.c_str(), X_OK) != 0) {
    return Status(StatusCode::kUnavailable, "no Chromium at '" + path +
                                                "' (install Debian's chromium, or set "
                                                "SERVOTUNE_CHROMIUM)");
  }
  std::unique_ptr<HeadlessChromium> browser(new HeadlessChromium);
  browser->deadline_ = std::chrono::steady_clock::now() +
                       std::chrono::milliseconds(static_cast<long>(timeout_s * 1e3));
  char dir_template[] = "/tmp/servotune-chromium-XXXXXX";
  if (::mkdtemp(dir_template) == nullptr) return SystemError("mkdtemp");
  browser->user_data_dir_ = dir_template;

  int commands[2], replies[2];  // [0] read end, [1] write end
  if (::pipe2(commands, O_CLOEXEC) != 0 || ::pipe2(replies, O_CLOEXEC) != 0)
    return SystemError("pipe");
  browser->to_browser_ = commands[1];
  browser->from_browser_ = replies[0];

  std::vector<std::string> args = {path,
                                   "--headless",
                                   "--disable-gpu",
                                   "--disable-quic",
                                   "--no-first-run",
                                   "--disable-background-networking",
                                   "--disable-component-update",
                                   "--disable-sync",
                                   "--hide-scrollbars",
                                   "--user-data-dir=" + browser->user_data_dir_,
                                   "--remote-debugging-pipe",
                                   "about:blank"};
  // The sandbox needs user namespaces that root in a container may not have.
  if (::geteuid() == 0) args.insert(args.begin() + 2, "--no-sandbox");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, commands[0], 3);
  posix_spawn_file_actions_adddup2(&actions, replies[1], 4);
  const std::string log = browser->user_data_dir_ + "/chromium.log";
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  const int spawned =
      posix_spawn(&browser->pid_, path.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(commands[0]);
  ::close(replies[1]);
  if (spawned != 0) {
    browser->pid_ = -1;
    errno = spawned;
    return SystemError("cannot start " + path);
  }
  return browser;
}

HeadlessChromium::~HeadlessChromium() {
  if (pid_ > 0) {
    (void)Send("{\"id\":0,\"method\":\"Browser.close\"}");
    // Give it a moment to close by itself, then end it.
    for (int i = 0; i < 50; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      ::usleep(20000);
    }
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  if (to_browser_ >= 0) ::close(to_browser_);
  if (from_browser_ >= 0) ::close(from_browser_);
  if (!user_data_dir_.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(user_data_dir_, ignored);
  }
}

std::string HeadlessChromium::LogTail() const {
  std::ifstream in(user_data_dir_ + "/chromium.log");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string log = ss.str();
  return log.size() > 600 ? log.substr(log.size() - 600) : log;
}

Status HeadlessChromium::Send(const std::string& message) {
  std::string bytes = message;
  bytes.push_back('\0');
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::write(to_browser_, bytes.data() + sent, bytes.size() - sent);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return SystemError("writing to chromium");
    sent += static_cast<std::size_t>(n);
  }
  return Status::Ok();
}

StatusOr<google::protobuf::Struct> HeadlessChromium::Receive() {
  for (;;) {
    const std::size_t end = buffer_.find('\0');
    if (end != std::string::npos) {
      google::protobuf::Struct message;
      const auto parsed =
          google::protobuf::util::JsonStringToMessage(buffer_.substr(0, end), &message);
      buffer_.erase(0, end + 1);
      if (!parsed.ok()) return Status(StatusCode::kInternal, "chromium sent unreadable JSON");
      return message;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline_ - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return Status(StatusCode::kDeadlineExceeded, "chromium did not answer in time");
    pollfd p{from_browser_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    char chunk[1 << 16];
    const ssize_t n = ::read(from_browser_, chunk, sizeof(chunk));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      return Status(StatusCode::kFailed, "chromium exited: " + LogTail());
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

StatusOr<google::protobuf::Struct> HeadlessChromium::Call(const std::string& method,
                                                          const std::string& params,
                                                          const std::string& session) {
  const int id = next_id_++;
  std::string message = "{\"id\":" + std::to_string(id) + ",\"method\":" + JsonString(method) +
                        ",\"params\":" + (params.empty() ? "{}" : params);
  if (!session.empty()) message += ",\"sessionId\":" + JsonString(session);
  message += "}";
  if (Status s = Send(message); !s.ok()) return s;
  for (;;) {
    StatusOr<google::protobuf::Struct> reply = Receive();
    if (!reply.ok()) return reply.status();
    const google::protobuf::Value* reply_id = Member(*reply, "id");
    if (reply_id == nullptr) {
      events_.push_back(std::move(*reply));
      continue;
    }
    if (static_cast<int>(reply_id->number_value()) != id) continue;
    if (const google::protobuf::Value* error = Member(*reply, "error")) {
      const google::protobuf::Value* text = Member(error->struct_value(), "message");
      return Status(StatusCode::kFailed,
                    method + ": " + (text ? text->string_value() : std::string("error")));
    }
    const google::protobuf::Value* result = Member(*reply, "result");
    return result ? result->struct_value() : google::protobuf::Struct();
  }
}

Status HeadlessChromium::WaitForEvent(const std::string& method, const std::string& session) {
  const auto matches = [&](const google::protobuf::Struct& e) {
    const google::protobuf::Value* m = Member(e, "method");
    const google::protobuf::Value* s = Member(e, "sessionId");
    return m && m->string_value() == method &&
           (session.empty() || (s && s->string_value() == session));
  };
  for (std::size_t i = 0; i < events_.size(); ++i) {
    if (matches(events_[i])) {
      events_.erase(events_.begin() + static_cast<long>(i));
      return Status::Ok();
    }
  }
  for (;;) {
    StatusOr<google::protobuf::Struct> message = Receive();
    if (!message.ok()) return message.status();
    if (matches(*message)) return Status::Ok();
    if (Member(*message, "id") == nullptr) events_.push_back(std::move(*message));
  }
}

}  // namespace servotune::report
