#include "worker_protocol.h"

#include <errno.h>
#include <poll.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cstring>

namespace servotune::server::protocol {

const char* FrameTypeName(FrameType type) {
  switch (type) {
    case FrameType::kHello:
      return "hello";
    case FrameType::kRequest:
      return "request";
    case FrameType::kStarted:
      return "started";
    case FrameType::kProgress:
      return "progress";
    case FrameType::kResult:
      return "result";
    case FrameType::kCancel:
      return "cancel";
  }
  return "unknown";
}

namespace {

bool KnownType(uint8_t t) {
  return t >= static_cast<uint8_t>(FrameType::kHello) &&
         t <= static_cast<uint8_t>(FrameType::kCancel);
}

std::string ErrnoText(int err) { return std::strerror(err); }

Status Malformed(FrameType type) {
  return {StatusCode::kInternal,
          std::string("worker protocol: malformed ") + FrameTypeName(type) + " frame"};
}

}  // namespace

int PollTimeoutMs(Clock::time_point deadline) {
  if (deadline == Clock::time_point::max()) return -1;
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::clamp<int64_t>(left.count() + 1, 0, 60'000));
}

Status WriteFrame(int fd, FrameType type, std::initializer_list<std::string_view> parts,
                  Clock::time_point deadline) {
  uint64_t length = 0;
  for (std::string_view p : parts) length += p.size();
  unsigned char header[kHeaderBytes];
  header[0] = static_cast<unsigned char>(type);
  for (int i = 0; i < 8; ++i) header[1 + i] = static_cast<unsigned char>(length >> (8 * i));

  iovec iov[8];
  int count = 0;
  iov[count++] = {header, kHeaderBytes};
  for (std::string_view p : parts) {
    if (p.empty()) continue;
    if (count == 8) return {StatusCode::kInternal, "worker protocol: too many frame parts"};
    iov[count++] = {const_cast<char*>(p.data()), p.size()};
  }
  iovec* next = iov;
  while (count > 0) {
    const ssize_t n = writev(fd, next, count);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        if (Clock::now() >= deadline) {
          return {StatusCode::kDeadlineExceeded, "worker protocol: the peer is not reading"};
        }
        pollfd p{fd, POLLOUT, 0};
        const int r = poll(&p, 1, PollTimeoutMs(deadline));
        if (r < 0 && errno != EINTR) return {StatusCode::kInternal, "poll: " + ErrnoText(errno)};
        continue;
      }
      if (errno == EPIPE) return {StatusCode::kUnavailable, "worker protocol: the peer closed"};
      return {StatusCode::kInternal, "worker protocol: write: " + ErrnoText(errno)};
    }
    // Drop the fully written iovecs and advance into the first partly written one.
    size_t written = static_cast<size_t>(n);
    while (count > 0 && written >= next->iov_len) {
      written -= next->iov_len;
      ++next;
      --count;
    }
    if (count > 0) {
      next->iov_base = static_cast<char*>(next->iov_base) + written;
      next->iov_len -= written;
    }
  }
  return Status::Ok();
}

StatusOr<std::optional<Frame>> FrameReader::Read(int fd) {
  for (;;) {
    if (header_got_ == kHeaderBytes && body_got_ == frame_.body.size()) {
      // A whole frame: hand it out and start the next one.
      std::optional<Frame> done(std::move(frame_));
      frame_ = Frame();
      header_got_ = 0;
      body_got_ = 0;
      return done;
    }
    char* dst;
    size_t want;
    if (header_got_ < kHeaderBytes) {
      dst = reinterpret_cast<char*>(header_) + header_got_;
      want = kHeaderBytes - header_got_;
    } else {
      dst = frame_.body.data() + body_got_;
      want = frame_.body.size() - body_got_;
    }
    const ssize_t n = read(fd, dst, want);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return std::optional<Frame>();
      return Status(StatusCode::kInternal, "worker protocol: read: " + ErrnoText(errno));
    }
    if (n == 0) {
      eof_ = true;
      const bool mid_frame = header_got_ > 0;
      return Status(StatusCode::kUnavailable,
                    mid_frame ? "worker protocol: the peer closed in the middle of a frame"
                              : "worker protocol: the peer closed");
    }
    if (header_got_ < kHeaderBytes) {
      header_got_ += static_cast<size_t>(n);
      if (header_got_ == kHeaderBytes) {
        if (!KnownType(header_[0])) {
          return Status(StatusCode::kInternal,
                        "worker protocol: unknown frame type " + std::to_string(header_[0]));
        }
        uint64_t length = 0;
        for (int i = 0; i < 8; ++i) length |= uint64_t{header_[1 + i]} << (8 * i);
        if (length > kMaxFrameBytes) {
          return Status(StatusCode::kInternal, "worker protocol: frame of " +
                                                   std::to_string(length) + " bytes is over the " +
                                                   std::to_string(kMaxFrameBytes) + " limit");
        }
        frame_.type = static_cast<FrameType>(header_[0]);
        frame_.body.resize(length);
      }
    } else {
      body_got_ += static_cast<size_t>(n);
    }
  }
}

BodyWriter& BodyWriter::Fixed(uint64_t v, int width) {
  for (int i = 0; i < width; ++i) bytes_.push_back(static_cast<char>(v >> (8 * i)));
  return *this;
}

BodyWriter& BodyWriter::F64(double v) { return Fixed(std::bit_cast<uint64_t>(v), 8); }

BodyWriter& BodyWriter::Str(std::string_view s) {
  U64(s.size());
  bytes_.append(s);
  return *this;
}

bool BodyReader::Fixed(uint64_t* v, int width) {
  if (rest_.size() < static_cast<size_t>(width)) return false;
  uint64_t x = 0;
  for (int i = 0; i < width; ++i) x |= uint64_t{static_cast<unsigned char>(rest_[i])} << (8 * i);
  rest_.remove_prefix(static_cast<size_t>(width));
  *v = x;
  return true;
}

bool BodyReader::U32(uint32_t* v) {
  uint64_t x;
  if (!Fixed(&x, 4)) return false;
  *v = static_cast<uint32_t>(x);
  return true;
}

bool BodyReader::I32(int32_t* v) {
  uint32_t x;
  if (!U32(&x)) return false;
  *v = static_cast<int32_t>(x);
  return true;
}

bool BodyReader::U64(uint64_t* v) { return Fixed(v, 8); }

bool BodyReader::I64(int64_t* v) {
  uint64_t x;
  if (!Fixed(&x, 8)) return false;
  *v = static_cast<int64_t>(x);
  return true;
}

bool BodyReader::F64(double* v) {
  uint64_t x;
  if (!Fixed(&x, 8)) return false;
  *v = std::bit_cast<double>(x);
  return true;
}

bool BodyReader::Str(std::string* s) {
  uint64_t size;
  if (!Fixed(&size, 8) || size > rest_.size()) return false;
  s->assign(rest_.substr(0, size));
  rest_.remove_prefix(size);
  return true;
}

std::string EncodeHello(const Hello& hello) {
  BodyWriter w;
  w.U32(hello.protocol_version).U32(static_cast<uint32_t>(hello.plugins.size()));
  for (const PluginInfo& p : hello.plugins) {
    w.Str(p.name).Str(p.version).Str(p.request_type).Str(p.result_type);
  }
  w.U32(static_cast<uint32_t>(hello.refused.size()));
  for (const auto& [path, reason] : hello.refused) w.Str(path).Str(reason);
  return std::move(w.bytes());
}

Status DecodeHello(std::string_view body, Hello* hello) {
  BodyReader r(body);
  uint32_t plugins = 0;
  if (!r.U32(&hello->protocol_version)) return Malformed(FrameType::kHello);
  if (hello->protocol_version != kProtocolVersion) {
    return {StatusCode::kInternal, "servotune-worker speaks protocol version " +
                                       std::to_string(hello->protocol_version) + ", the server " +
                                       std::to_string(kProtocolVersion)};
  }
  if (!r.U32(&plugins)) return Malformed(FrameType::kHello);
  hello->plugins.clear();
  for (uint32_t i = 0; i < plugins; ++i) {
    PluginInfo p;
    if (!r.Str(&p.name) || !r.Str(&p.version) || !r.Str(&p.request_type) ||
        !r.Str(&p.result_type)) {
      return Malformed(FrameType::kHello);
    }
    hello->plugins.push_back(std::move(p));
  }
  uint32_t refused = 0;
  if (!r.U32(&refused)) return Malformed(FrameType::kHello);
  hello->refused.clear();
  for (uint32_t i = 0; i < refused; ++i) {
    std::string path, reason;
    if (!r.Str(&path) || !r.Str(&reason)) return Malformed(FrameType::kHello);
    hello->refused.emplace_back(std::move(path), std::move(reason));
  }
  if (!r.rest().empty()) return Malformed(FrameType::kHello);
  return Status::Ok();
}

std::string EncodeRequestPrefix(uint64_t job, std::string_view plugin) {
  BodyWriter w;
  w.U64(job).Str(plugin);
  return std::move(w.bytes());
}

Status DecodeRequest(std::string_view body, uint64_t* job, std::string* plugin,
                     size_t* payload_offset) {
  BodyReader r(body);
  if (!r.U64(job) || !r.Str(plugin)) return Malformed(FrameType::kRequest);
  *payload_offset = r.offset_in(body);
  return Status::Ok();
}

std::string EncodeProgress(const Progress& p) {
  BodyWriter w;
  w.U64(p.job).F64(p.progress).I64(p.iteration).F64(p.objective).Str(p.message);
  return std::move(w.bytes());
}

Status DecodeProgress(std::string_view body, Progress* p) {
  BodyReader r(body);
  if (!r.U64(&p->job) || !r.F64(&p->progress) || !r.I64(&p->iteration) || !r.F64(&p->objective) ||
      !r.Str(&p->message) || !r.rest().empty()) {
    return Malformed(FrameType::kProgress);
  }
  return Status::Ok();
}

std::string EncodeResultPrefix(uint64_t job, const Status& status) {
  BodyWriter w;
  w.U64(job).I32(static_cast<int32_t>(status.code())).Str(status.message()).Str(status.field());
  return std::move(w.bytes());
}

Status DecodeResult(std::string_view body, uint64_t* job, Status* status, size_t* result_offset) {
  BodyReader r(body);
  int32_t code = 0;
  std::string message, field;
  if (!r.U64(job) || !r.I32(&code) || !r.Str(&message) || !r.Str(&field)) {
    return Malformed(FrameType::kResult);
  }
  *status = StatusAt(static_cast<StatusCode>(code), std::move(field), std::move(message));
  *result_offset = r.offset_in(body);
  return Status::Ok();
}

std::string EncodeJob(uint64_t job) {
  BodyWriter w;
  w.U64(job);
  return std::move(w.bytes());
}

Status DecodeJob(std::string_view body, FrameType type, uint64_t* job) {
  BodyReader r(body);
  if (!r.U64(job) || !r.rest().empty()) return Malformed(type);
  return Status::Ok();
}

}  // namespace servotune::server::protocol
