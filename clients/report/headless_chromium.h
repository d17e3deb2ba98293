// Debian's Chromium driven headless over the DevTools protocol on a pipe (--remote-debugging-pipe:
// the browser reads NUL-terminated JSON commands on fd 3 and writes replies and events on fd 4).
// One instance owns the browser process, its pipes and its fresh user-data directory, and closes
// all three when destroyed.
#pragma once

#include <google/protobuf/struct.pb.h>
#include <sys/types.h>

#include <chrono>
#include <memory>
#include <string>

#include "servotune/sdk/status.h"

namespace servotune::report {

class HeadlessChromium {
 public:
  // executable empty: $SERVOTUNE_CHROMIUM, else /usr/bin/chromium. Every later call fails with
  // kDeadlineExceeded once `timeout_s` has passed since the start.
  static StatusOr<std::unique_ptr<HeadlessChromium>> Start(const std::string& executable,
                                                           double timeout_s);
  ~HeadlessChromium();
  HeadlessChromium(const HeadlessChromium&) = delete;
  HeadlessChromium& operator=(const HeadlessChromium&) = delete;

  // Sends a command (params: a JSON object's text) and returns its "result"; a protocol error is
  // kFailed with its message. Events received meanwhile are kept for WaitForEvent.
  StatusOr<google::protobuf::Struct> Call(const std::string& method, const std::string& params,
                                          const std::string& session = "");
  // Waits for an event of that method (from that session).
  Status WaitForEvent(const std::string& method, const std::string& session = "");

 private:
  HeadlessChromium() = default;
  Status Send(const std::string& message);
  StatusOr<google::protobuf::Struct> Receive();  // the next message
  std::string LogTail() const;

  pid_t pid_ = -1;
  int to_browser_ = -1, from_browser_ = -1;
  std::string user_data_dir_;
  std::string buffer_;
  int next_id_ = 1;
  std::vector<google::protobuf::Struct> events_;
  std::chrono::steady_clock::time_point deadline_;
};

}  // namespace servotune::report
