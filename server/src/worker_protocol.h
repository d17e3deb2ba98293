// The pipe protocol between the server's WorkerPool and a servotune-worker process.
//
// A frame on the wire is   type (1 byte) | body length (u64, little-endian) | body.
// Bodies are fixed-width little-endian integers, IEEE-754 doubles and strings (u64 length + bytes);
// the bulk bytes of a request or result are the rest of the body, so a 20 MB payload is written
// with writev straight from the caller's buffer and read straight into one allocation.
//
//   worker -> server  kHello     protocol version, plugins, refused libraries (once, at start)
//   server -> worker  kRequest   job id, plugin name, request bytes
//   worker -> server  kStarted   job id (the request was read whole and the plugin is running)
//   worker -> server  kProgress  job id, progress, iteration, objective, message
//   worker -> server  kResult    job id, code, message, field, result bytes
//   server -> worker  kCancel    job id
//
// Job ids let either side drop a frame that belongs to an earlier job (a cancel that crossed the
// result on the pipe, say).
#pragma once

#include <chrono>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "plugin_info.h"
#include "servotune/sdk/clock.h"
#include "servotune/sdk/status.h"

namespace servotune::server::protocol {

inline constexpr uint32_t kProtocolVersion = 1;
// Larger frames are taken as a corrupt stream (payloads are limited far below this by the server).
inline constexpr uint64_t kMaxFrameBytes = uint64_t{1} << 30;
inline constexpr size_t kHeaderBytes = 9;

enum class FrameType : uint8_t {
  kHello = 1,
  kRequest = 2,
  kStarted = 3,
  kProgress = 4,
  kResult = 5,
  kCancel = 6,
};
const char* FrameTypeName(FrameType type);

struct Frame {
  FrameType type = FrameType::kHello;
  std::string body;
};

// Milliseconds poll() may wait before `deadline` (-1: forever, for Clock::time_point::max()).
int PollTimeoutMs(Clock::time_point deadline);

// Writes one frame whose body is the concatenation of `parts`. Survives partial writes and EINTR;
// on a non-blocking fd it waits for room with poll() until `deadline` (kDeadlineExceeded after).
// A closed peer is kUnavailable (SIGPIPE must be ignored by the process; see WorkerPool::Start).
Status WriteFrame(int fd, FrameType type, std::initializer_list<std::string_view> parts,
                  Clock::time_point deadline = Clock::time_point::max());

// Reassembles frames from a byte stream, across any number of short reads.
class FrameReader {
 public:
  // Reads until one whole frame is buffered and returns it. On a blocking fd this waits for the
  // frame; on a non-blocking fd it returns nullopt when no more bytes are available yet.
  // End of stream is kUnavailable (at_eof() is then true); a corrupt header is kInternal.
  StatusOr<std::optional<Frame>> Read(int fd);
  bool at_eof() const { return eof_; }

 private:
  unsigned char header_[kHeaderBytes] = {};
  size_t header_got_ = 0;
  Frame frame_;
  size_t body_got_ = 0;
  bool eof_ = false;
};

// Appends fixed-width fields to a frame body.
class BodyWriter {
 public:
  BodyWriter& U32(uint32_t v) { return Fixed(v, 4); }
  BodyWriter& I32(int32_t v) { return Fixed(static_cast<uint32_t>(v), 4); }
  BodyWriter& U64(uint64_t v) { return Fixed(v, 8); }
  BodyWriter& I64(int64_t v) { return Fixed(static_cast<uint64_t>(v), 8); }
  BodyWriter& F64(double v);
  BodyWriter& Str(std::string_view s);
  std::string& bytes() { return bytes_; }

 private:
  BodyWriter& Fixed(uint64_t v, int width);
  std::string bytes_;
};

// Reads the fields BodyWriter wrote; every getter returns false when the body is too short.
class BodyReader {
 public:
  explicit BodyReader(std::string_view body) : rest_(body) {}
  bool U32(uint32_t* v);
  bool I32(int32_t* v);
  bool U64(uint64_t* v);
  bool I64(int64_t* v);
  bool F64(double* v);
  bool Str(std::string* s);
  std::string_view rest() const { return rest_; }
  size_t offset_in(std::string_view whole) const { return whole.size() - rest_.size(); }

 private:
  bool Fixed(uint64_t* v, int width);
  std::string_view rest_;
};

// The typed messages. Encode* return a body (for kRequest and kResult, the body's prefix: the bulk
// bytes follow as a second part of WriteFrame). Decode* return kInternal naming the frame when a
// body is malformed.
struct Hello {
  uint32_t protocol_version = kProtocolVersion;
  std::vector<PluginInfo> plugins;
  std::vector<std::pair<std::string, std::string>> refused;  // (path, reason)
};
std::string EncodeHello(const Hello& hello);
Status DecodeHello(std::string_view body, Hello* hello);

// Request body: job, plugin, then the request bytes. `payload_offset` is where they start.
std::string EncodeRequestPrefix(uint64_t job, std::string_view plugin);
Status DecodeRequest(std::string_view body, uint64_t* job, std::string* plugin,
                     size_t* payload_offset);

struct Progress {
  uint64_t job = 0;
  double progress = -1;
  int64_t iteration = 0;
  double objective = 0;
  std::string message;
};
std::string EncodeProgress(const Progress& p);
Status DecodeProgress(std::string_view body, Progress* p);

// Result body: job, code, message, field, then the result bytes from `result_offset`.
std::string EncodeResultPrefix(uint64_t job, const Status& status);
Status DecodeResult(std::string_view body, uint64_t* job, Status* status, size_t* result_offset);

// kStarted and kCancel carry only the job id.
std::string EncodeJob(uint64_t job);
Status DecodeJob(std::string_view body, FrameType type, uint64_t* job);

}  // namespace servotune::server::protocol
