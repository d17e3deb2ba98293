// The pipe framing between the server and servotune-worker: frames survive being split into any
// number of short reads, big frames pass whole, and a peer that closes or sends garbage is a
// Status, never a crash or a SIGPIPE.
#include "worker_protocol.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <random>
#include <thread>

namespace servotune::server::protocol {
namespace {

class Pipe {
 public:
  Pipe() { EXPECT_EQ(pipe2(fds_, O_CLOEXEC), 0); }
  ~Pipe() {
    CloseRead();
    CloseWrite();
  }
  int read_end() const { return fds_[0]; }
  int write_end() const { return fds_[1]; }
  void CloseRead() {
    if (fds_[0] >= 0) close(fds_[0]);
    fds_[0] = -1;
  }
  void CloseWrite() {
    if (fds_[1] >= 0) close(fds_[1]);
    fds_[1] = -1;
  }

 private:
  int fds_[2] = {-1, -1};
};

// Serialises a frame the way WriteFrame puts it on the wire, by writing it to a pipe and reading
// the bytes back raw.
std::string WireBytes(FrameType type, std::string_view body) {
  Pipe p;
  std::string wire;
  std::thread reader([&] {
    char buf[4096];
    ssize_t n;
    while ((n = read(p.read_end(), buf, sizeof buf)) > 0) wire.append(buf, static_cast<size_t>(n));
  });
  EXPECT_TRUE(WriteFrame(p.write_end(), type, {body}).ok());
  p.CloseWrite();
  reader.join();
  return wire;
}

TEST(WorkerProtocol, TheHeaderIsTypeThenLittleEndianLength) {
  const std::string wire = WireBytes(FrameType::kCancel, "abc");
  ASSERT_EQ(wire.size(), kHeaderBytes + 3);
  EXPECT_EQ(wire[0], static_cast<char>(FrameType::kCancel));
  EXPECT_EQ(wire.substr(1, 8), std::string("\x03\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(wire.substr(9), "abc");
}

TEST(WorkerProtocol, FramesSplitIntoOneByteWritesAreReassembled) {
  std::string wire = WireBytes(FrameType::kProgress, "first body");
  wire += WireBytes(FrameType::kResult, "");
  wire += WireBytes(FrameType::kRequest, std::string("\0\1\2", 3));
  Pipe p;
  std::thread writer([&] {
    for (char c : wire) {
      ASSERT_EQ(write(p.write_end(), &c, 1), 1);
      if (c % 7 == 0) std::this_thread::yield();
    }
    p.CloseWrite();
  });
  FrameReader reader;
  std::vector<Frame> frames;
  for (;;) {
    auto f = reader.Read(p.read_end());  // blocking fd: waits for each whole frame
    if (!f.ok()) {
      EXPECT_TRUE(reader.at_eof());
      EXPECT_EQ(f.status().code(), StatusCode::kUnavailable);
      break;
    }
    ASSERT_TRUE(f->has_value());
    frames.push_back(std::move(**f));
  }
  writer.join();
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].type, FrameType::kProgress);
  EXPECT_EQ(frames[0].body, "first body");
  EXPECT_EQ(frames[1].type, FrameType::kResult);
  EXPECT_EQ(frames[1].body, "");
  EXPECT_EQ(frames[2].type, FrameType::kRequest);
  EXPECT_EQ(frames[2].body, std::string("\0\1\2", 3));
}

TEST(WorkerProtocol, NonBlockingReadReturnsNothingUntilTheFrameIsWhole) {
  Pipe p;
  fcntl(p.read_end(), F_SETFL, O_NONBLOCK);
  const std::string wire = WireBytes(FrameType::kStarted, EncodeJob(42));
  FrameReader reader;
  for (size_t i = 0; i + 1 < wire.size(); ++i) {
    ASSERT_EQ(write(p.write_end(), &wire[i], 1), 1);
    auto f = reader.Read(p.read_end());
    ASSERT_TRUE(f.ok()) << f.status().ToString();
    EXPECT_FALSE(f->has_value()) << "after " << i + 1 << " bytes";
  }
  ASSERT_EQ(write(p.write_end(), &wire.back(), 1), 1);
  auto f = reader.Read(p.read_end());
  ASSERT_TRUE(f.ok() && f->has_value());
  uint64_t job = 0;
  ASSERT_TRUE(DecodeJob((*f)->body, FrameType::kStarted, &job).ok());
  EXPECT_EQ(job, 42u);
}

TEST(WorkerProtocol, ATwentyMegabyteFrameInPartsArrivesWhole) {
  std::mt19937_64 rng(5);
  std::string bulk(20u << 20, '\0');
  for (char& c : bulk) c = static_cast<char>(rng());
  const std::string prefix = EncodeRequestPrefix(7, "test_noop");
  Pipe p;
  Status written;
  std::thread writer([&] {
    written = WriteFrame(p.write_end(), FrameType::kRequest, {prefix, bulk});
    p.CloseWrite();
  });
  FrameReader reader;
  auto f = reader.Read(p.read_end());
  writer.join();
  ASSERT_TRUE(written.ok()) << written.ToString();
  ASSERT_TRUE(f.ok() && f->has_value()) << f.status().ToString();
  uint64_t job = 0;
  std::string plugin;
  size_t offset = 0;
  ASSERT_TRUE(DecodeRequest((*f)->body, &job, &plugin, &offset).ok());
  EXPECT_EQ(job, 7u);
  EXPECT_EQ(plugin, "test_noop");
  EXPECT_TRUE(std::string_view((*f)->body).substr(offset) == bulk);
}

TEST(WorkerProtocol, MessagesRoundTrip) {
  Hello hello;
  hello.plugins.push_back(
      {"analysis", "0.1.0", "servotune.v1.AnalysisRequest", "servotune.v1.AnalysisResult"});
  hello.plugins.push_back({"test_noop", "2", "a", "b"});
  hello.refused.emplace_back("/x/servotune_bad.so", "built for plugin API version 999");
  Hello back;
  ASSERT_TRUE(DecodeHello(EncodeHello(hello), &back).ok());
  ASSERT_EQ(back.plugins.size(), 2u);
  EXPECT_EQ(back.plugins[0].result_type, "servotune.v1.AnalysisResult");
  EXPECT_EQ(back.plugins[1].name, "test_noop");
  ASSERT_EQ(back.refused.size(), 1u);
  EXPECT_EQ(back.refused[0].second, "built for plugin API version 999");

  Progress p{9, 0.25, -3, std::numeric_limits<double>::infinity(), "iteration 3"};
  Progress q;
  ASSERT_TRUE(DecodeProgress(EncodeProgress(p), &q).ok());
  EXPECT_EQ(q.job, 9u);
  EXPECT_EQ(q.progress, 0.25);
  EXPECT_EQ(q.iteration, -3);
  EXPECT_TRUE(std::isinf(q.objective));
  EXPECT_EQ(q.message, "iteration 3");

  const std::string body =
      EncodeResultPrefix(11, StatusAt(StatusCode::kInfeasible, "notches[2]", "no notch fits")) +
      "BYTES";
  uint64_t job = 0;
  Status status;
  size_t offset = 0;
  ASSERT_TRUE(DecodeResult(body, &job, &status, &offset).ok());
  EXPECT_EQ(job, 11u);
  EXPECT_EQ(status.code(), StatusCode::kInfeasible);
  EXPECT_EQ(status.message(), "no notch fits");
  EXPECT_EQ(status.field(), "notches[2]");
  EXPECT_EQ(body.substr(offset), "BYTES");
}

TEST(WorkerProtocol, MalformedBodiesAreStatuses) {
  Hello hello;
  std::string good = EncodeHello(Hello{});
  EXPECT_EQ(DecodeHello(good.substr(0, good.size() - 1), &hello).code(), StatusCode::kInternal);
  std::string newer = good;
  newer[0] = 2;  // protocol version 2
  Status st = DecodeHello(newer, &hello);
  EXPECT_NE(st.message().find("protocol version 2"), std::string::npos) << st.message();
  Progress p;
  EXPECT_FALSE(DecodeProgress("short", &p).ok());
  // A string length pointing past the end of the body.
  BodyWriter w;
  w.U64(1).U64(uint64_t{1} << 40);
  uint64_t job;
  std::string plugin;
  size_t offset;
  EXPECT_FALSE(DecodeRequest(w.bytes(), &job, &plugin, &offset).ok());
}

TEST(WorkerProtocol, CorruptHeadersAreStatuses) {
  for (const std::string& header :
       {std::string("\x63\0\0\0\0\0\0\0\0", 9),                     // unknown type 99
        std::string("\x01\xff\xff\xff\xff\xff\xff\xff\x7f", 9)}) {  // 2^63-byte frame
    Pipe p;
    ASSERT_EQ(write(p.write_end(), header.data(), header.size()), 9);
    FrameReader reader;
    auto f = reader.Read(p.read_end());
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(f.status().code(), StatusCode::kInternal) << f.status().ToString();
    EXPECT_FALSE(reader.at_eof());
  }
}

TEST(WorkerProtocol, APeerThatClosesMidFrameIsUnavailable) {
  Pipe p;
  const std::string wire = WireBytes(FrameType::kResult, "0123456789");
  ASSERT_EQ(write(p.write_end(), wire.data(), 12), 12);
  p.CloseWrite();
  FrameReader reader;
  auto f = reader.Read(p.read_end());
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(f.status().message().find("middle of a frame"), std::string::npos);
}

TEST(WorkerProtocol, WritingToAClosedPeerIsUnavailableNotSigpipe) {
  // What WorkerPool::Start arranges for the server.
  signal(SIGPIPE, SIG_IGN);
  Pipe p;
  p.CloseRead();
  const std::string big(1 << 20, 'x');
  Status st = WriteFrame(p.write_end(), FrameType::kRequest, {big});
  EXPECT_EQ(st.code(), StatusCode::kUnavailable) << st.ToString();
}

TEST(WorkerProtocol, AFullNonBlockingPipeTimesOutAtTheDeadline) {
  Pipe p;  // nobody reads it
  fcntl(p.write_end(), F_SETFL, O_NONBLOCK);
  const std::string big(4 << 20, 'x');
  const auto start = Clock::now();
  Status st = WriteFrame(p.write_end(), FrameType::kRequest, {big},
                         Clock::now() + std::chrono::milliseconds(100));
  EXPECT_EQ(st.code(), StatusCode::kDeadlineExceeded) << st.ToString();
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(100));
}

}  // namespace
}  // namespace servotune::server::protocol
