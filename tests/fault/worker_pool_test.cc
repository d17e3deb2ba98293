// The worker pool against real servotune-worker processes and the test plugins of tests/plugins:
// plugins that crash, hang, ignore a cancel or move tens of megabytes fail (or succeed) alone, and
// the pool keeps serving. Time bounds here are loose on purpose: they check behaviour (progress
// keeps coming, a cancel is not ignored, two workers overlap), not speed.
#include "worker_pool.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include "servotune/v1/test_plugins.pb.h"

namespace servotune::server {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

WorkerPoolOptions Options(int workers = 1, std::string plugin_dir = SERVOTUNE_PLUGIN_DIR) {
  WorkerPoolOptions options;
  options.worker_executable = SERVOTUNE_BINARY_DIR "/bin/servotune-worker";
  options.plugin_dir = std::move(plugin_dir);
  options.workers = workers;
  options.cancel_grace = milliseconds(500);
  return options;
}

std::unique_ptr<WorkerPool> StartPool(const WorkerPoolOptions& options) {
  auto pool = WorkerPool::Start(options);
  EXPECT_TRUE(pool.ok()) << pool.status().ToString();
  return pool.ok() ? std::move(pool).value() : nullptr;
}

std::string SleepRequest(uint32_t duration_ms, uint32_t interval_ms = 100,
                         bool ignore_cancel = false) {
  v1::TestSleepRequest r;
  r.set_duration_ms(duration_ms);
  r.set_progress_interval_ms(interval_ms);
  r.set_ignore_cancel(ignore_cancel);
  return r.SerializeAsString();
}

std::string CrashRequest(v1::TestCrashRequest::How how, int exit_code = 0) {
  v1::TestCrashRequest r;
  r.set_how(how);
  r.set_exit_code(exit_code);
  return r.SerializeAsString();
}

std::string NoopRequest(std::string data) {
  v1::TestNoopPayload r;
  r.set_data(std::move(data));
  return r.SerializeAsString();
}

WorkOutcome RunOn(WorkerPool& pool, const std::string& plugin, const std::string& request,
                  milliseconds timeout = milliseconds(0), const WorkProgressFn& progress = {},
                  const WorkCancelledFn& cancelled = {}) {
  return pool.Run(plugin, request, timeout, progress, cancelled);
}

void ExpectNoopWorks(WorkerPool& pool) {
  const std::string request = NoopRequest("still serving");
  WorkOutcome out = RunOn(pool, "test_noop", request);
  EXPECT_TRUE(out.status.ok()) << out.status.ToString();
  EXPECT_EQ(out.result, request);
}

TEST(WorkerPool, StartListsThePluginsTheWorkerLoaded) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  const PluginInfo* noop = pool->Find("test_noop");
  ASSERT_NE(noop, nullptr);
  EXPECT_EQ(noop->version, "0.1.0");
  EXPECT_EQ(noop->request_type, "servotune.v1.TestNoopPayload");
  EXPECT_EQ(noop->result_type, "servotune.v1.TestNoopPayload");
  ASSERT_NE(pool->Find("test_sleep"), nullptr);
  EXPECT_EQ(pool->Find("test_sleep")->result_type, "servotune.v1.TestSleepResult");
  EXPECT_NE(pool->Find("test_crash"), nullptr);
  EXPECT_EQ(pool->Find("no_such_plugin"), nullptr);
}

TEST(WorkerPool, NoopRoundTrip) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  for (const std::string& data : {std::string(), std::string("abc"), std::string("\0\xff", 2)}) {
    const std::string request = NoopRequest(data);
    WorkOutcome out = RunOn(*pool, "test_noop", request);
    ASSERT_TRUE(out.status.ok()) << out.status.ToString();
    EXPECT_EQ(out.result, request);
  }
  EXPECT_EQ(pool->busy(), 0);
}

TEST(WorkerPool, APluginWritingToStdoutOrReadingStdinDoesNotCorruptTheProtocol) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  v1::TestNoopPayload payload;
  payload.set_data("hello");
  payload.set_print_to_stdout(true);
  const std::string request = payload.SerializeAsString();
  for (int i = 0; i < 3; ++i) {
    WorkOutcome out = RunOn(*pool, "test_noop", request);
    ASSERT_TRUE(out.status.ok()) << out.status.ToString();
    EXPECT_EQ(out.result, request);
  }
}

TEST(WorkerPool, TwentyMegabytePayloadRoundTripsByteExact) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  std::mt19937_64 rng(42);
  std::string data(20u << 20, '\0');
  for (size_t i = 0; i + 8 <= data.size(); i += 8) {
    const uint64_t x = rng();
    std::memcpy(&data[i], &x, 8);
  }
  const std::string request = NoopRequest(data);
  WorkOutcome out = RunOn(*pool, "test_noop", request);
  ASSERT_TRUE(out.status.ok()) << out.status.ToString();
  ASSERT_EQ(out.result.size(), request.size());
  EXPECT_TRUE(out.result == request);
}

TEST(WorkerPool, UnknownPluginIsNotFound) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  WorkOutcome out = RunOn(*pool, "no_such_plugin", "");
  EXPECT_EQ(out.status.code(), StatusCode::kNotFound);
  EXPECT_EQ(out.status.field(), "plugin");
  EXPECT_NE(out.status.message().find("no_such_plugin"), std::string::npos);
}

TEST(WorkerPool, PluginErrorsComeBackAsTheirStatus) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  WorkOutcome out = RunOn(*pool, "test_noop", "\xff\xff\xff garbage");
  EXPECT_EQ(out.status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(out.status.field(), "payload");
  EXPECT_NE(out.status.message().find("servotune.v1.TestNoopPayload"), std::string::npos)
      << out.status.message();
  ExpectNoopWorks(*pool);
}

// Gaps between forwarded reports, for a plugin reporting every `interval_ms`.
std::vector<double> ProgressGaps(WorkerPool& pool, uint32_t duration_ms, uint32_t interval_ms,
                                 WorkOutcome* out) {
  std::vector<double> gaps;
  const auto start = Clock::now();
  auto last = start;
  *out = RunOn(pool, "test_sleep", SleepRequest(duration_ms, interval_ms), milliseconds(0),
               [&](double progress, int64_t, double, std::string_view message) {
                 EXPECT_GE(progress, 0.0);
                 EXPECT_LE(progress, 1.0);
                 EXPECT_EQ(message, "sleeping");
                 const auto now = Clock::now();
                 gaps.push_back(std::chrono::duration<double>(now - last).count());
                 last = now;
               });
  gaps.push_back(std::chrono::duration<double>(Clock::now() - last).count());  // to the end
  return gaps;
}

TEST(WorkerPool, ProgressArrivesAtLeastOnceASecond) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  // A plugin reporting every 900 ms: nothing may be held back by the rate limit.
  WorkOutcome out;
  std::vector<double> gaps = ProgressGaps(*pool, 3000, 900, &out);
  ASSERT_TRUE(out.status.ok()) << out.status.ToString();
  ASSERT_GE(gaps.size(), 4u);
  for (size_t i = 0; i < gaps.size(); ++i) EXPECT_LT(gaps[i], 1.0) << "gap " << i;

  v1::TestSleepResult result;
  ASSERT_TRUE(result.ParseFromString(out.result));
  EXPECT_GE(result.slept_ms(), 3000u);
  EXPECT_EQ(result.reports(), 4u);  // at 0, 0.9, 1.8, 2.7 s
}

TEST(WorkerPool, FastProgressIsThrottledToTwentyASecondButKeepsComing) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  // The plugin reports every millisecond for 1.5 s.
  WorkOutcome out;
  std::vector<double> gaps = ProgressGaps(*pool, 1500, 1, &out);
  ASSERT_TRUE(out.status.ok()) << out.status.ToString();
  const size_t forwarded = gaps.size() - 1;
  EXPECT_LE(forwarded, 1.5 * 20 + 2) << "more than 20 reports a second were forwarded";
  EXPECT_GE(forwarded, 10u) << "the rate limit dropped too much";
  for (size_t i = 0; i < gaps.size(); ++i) EXPECT_LT(gaps[i], 1.0) << "gap " << i;
}

TEST(WorkerPool, CancelReturnsCancelledWithinOneProgressInterval) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  std::atomic<bool> cancel{false};
  Clock::time_point cancel_time;
  std::thread canceller([&] {
    std::this_thread::sleep_for(milliseconds(500));
    cancel_time = Clock::now();
    cancel = true;
  });
  const auto start = Clock::now();
  WorkOutcome out = RunOn(*pool, "test_sleep", SleepRequest(10'000, 100), milliseconds(0), {},
                          [&] { return cancel.load(); });
  const auto end = Clock::now();
  canceller.join();
  EXPECT_EQ(out.status.code(), StatusCode::kCancelled) << out.status.ToString();
  // The plugin looks at its token every 100 ms: it stops within one interval (plus the pool's
  // 20 ms poll and scheduling), well before the 500 ms grace would kill it.
  const double after_cancel = std::chrono::duration<double>(end - cancel_time).count();
  EXPECT_LT(after_cancel, 0.1 + 0.3) << "took " << after_cancel << " s after the cancel";
  EXPECT_LT(std::chrono::duration<double>(end - start).count(), 2.0);
  // The worker was not killed: it serves the next request.
  EXPECT_EQ(pool->idle_worker_pids().size(), 1u);
  ExpectNoopWorks(*pool);
}

TEST(WorkerPool, APluginThatIgnoresCancelIsKilledAfterTheGrace) {
  std::vector<std::string> events;
  std::mutex events_mu;
  WorkerPoolOptions options = Options();
  options.log = [&](const std::string& e) {
    std::lock_guard<std::mutex> lock(events_mu);
    events.push_back(e);
  };
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  const int pid = pool->idle_worker_pids().at(0);
  std::atomic<bool> cancel{false};
  std::thread canceller([&] {
    std::this_thread::sleep_for(milliseconds(300));
    cancel = true;
  });
  const auto start = Clock::now();
  WorkOutcome out = RunOn(*pool, "test_sleep", SleepRequest(10'000, 100, /*ignore_cancel=*/true),
                          milliseconds(0), {}, [&] { return cancel.load(); });
  const double elapsed = SecondsSince(start);
  canceller.join();
  EXPECT_EQ(out.status.code(), StatusCode::kCancelled) << out.status.ToString();
  EXPECT_NE(out.status.message().find("killed"), std::string::npos) << out.status.message();
  EXPECT_GE(elapsed, 0.3 + 0.5);  // cancel, then the whole grace
  EXPECT_LT(elapsed, 0.3 + 0.5 + 1.0);
  EXPECT_NE(kill(pid, 0), 0) << "the worker that ignored the cancel is still alive";
  ExpectNoopWorks(*pool);
  std::lock_guard<std::mutex> lock(events_mu);
  bool logged = false;
  for (const auto& e : events) logged |= e.find("killed") != std::string::npos;
  EXPECT_TRUE(logged);
}

TEST(WorkerPool, TimeoutIsDeadlineExceeded) {
  auto pool = StartPool(Options());
  ASSERT_NE(pool, nullptr);
  for (bool ignore_cancel : {false, true}) {
    const auto start = Clock::now();
    WorkOutcome out =
        RunOn(*pool, "test_sleep", SleepRequest(10'000, 100, ignore_cancel), milliseconds(300));
    const double elapsed = SecondsSince(start);
    EXPECT_EQ(out.status.code(), StatusCode::kDeadlineExceeded) << out.status.ToString();
    EXPECT_NE(out.status.message().find("test_sleep"), std::string::npos);
    EXPECT_NE(out.status.message().find("300 ms"), std::string::npos) << out.status.message();
    EXPECT_GE(elapsed, 0.3);
    // A plugin that honours the cancel stops within its interval; one that does not is killed
    // at the end of the grace.
    EXPECT_LT(elapsed, ignore_cancel ? 0.3 + 0.5 + 1.0 : 0.3 + 0.4)
        << "ignore_cancel " << ignore_cancel;
    ExpectNoopWorks(*pool);
  }
}

TEST(WorkerPool, WaitingForAWorkerCountsAgainstTheTimeout) {
  auto pool = StartPool(Options(1));
  ASSERT_NE(pool, nullptr);
  std::thread long_job([&] { RunOn(*pool, "test_sleep", SleepRequest(1500)); });
  while (pool->busy() == 0) std::this_thread::sleep_for(milliseconds(5));
  WorkOutcome out = RunOn(*pool, "test_noop", NoopRequest("x"), milliseconds(200));
  EXPECT_EQ(out.status.code(), StatusCode::kDeadlineExceeded) << out.status.ToString();
  long_job.join();
}

struct CrashCase {
  v1::TestCrashRequest::How how;
  int exit_code;
  const char* expected;
};

class WorkerPoolCrash : public ::testing::TestWithParam<CrashCase> {};

TEST_P(WorkerPoolCrash, FailsTheRequestNamingHowAndTheNextRequestSucceeds) {
  std::vector<std::string> events;
  std::mutex events_mu;
  WorkerPoolOptions options = Options();
  options.log = [&](const std::string& e) {
    std::lock_guard<std::mutex> lock(events_mu);
    events.push_back(e);
  };
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  const CrashCase& c = GetParam();
  WorkOutcome out = RunOn(*pool, "test_crash", CrashRequest(c.how, c.exit_code));
  EXPECT_EQ(out.status.code(), StatusCode::kInternal);
  EXPECT_EQ(out.status.message(), std::string("plugin 'test_crash' crashed: ") + c.expected);
  ExpectNoopWorks(*pool);
  ExpectNoopWorks(*pool);
  std::lock_guard<std::mutex> lock(events_mu);
  bool logged = false;
  for (const auto& e : events) logged |= e.find(c.expected) != std::string::npos;
  EXPECT_TRUE(logged) << "the crash was not logged";
}

INSTANTIATE_TEST_SUITE_P(
    Crashes, WorkerPoolCrash,
    ::testing::Values(CrashCase{v1::TestCrashRequest::SEGFAULT, 0, "SIGSEGV (signal 11)"},
                      CrashCase{v1::TestCrashRequest::ABORT, 0, "SIGABRT (signal 6)"},
                      CrashCase{v1::TestCrashRequest::EXIT, 3, "exited with code 3"}),
    [](const auto& info) { return std::string(v1::TestCrashRequest::How_Name(info.param.how)); });

TEST(WorkerPool, ACrashIsSeenEvenWhenAForkedChildHoldsThePipes) {
  auto pool = StartPool(Options(1));
  ASSERT_NE(pool, nullptr);
  const auto start = Clock::now();
  WorkOutcome out =
      RunOn(*pool, "test_crash", CrashRequest(v1::TestCrashRequest::FORK_AND_SEGFAULT));
  EXPECT_EQ(out.status.message(), "plugin 'test_crash' crashed: SIGSEGV (signal 11)");
  // Noticed by waitid on the pool's 20 ms tick, not by an end of stream 30 s later.
  EXPECT_LT(SecondsSince(start), 2.0);
  ExpectNoopWorks(*pool);
}

TEST(WorkerPool, AWorkerKilledWhileIdleIsReplacedWithoutFailingARequest) {
  auto pool = StartPool(Options(1));
  ASSERT_NE(pool, nullptr);
  // Killed and left for the pool to notice: the request goes to a new worker and succeeds.
  for (bool wait_for_death : {true, false}) {
    const int pid = pool->idle_worker_pids().at(0);
    ASSERT_EQ(kill(pid, SIGKILL), 0);
    if (wait_for_death) std::this_thread::sleep_for(milliseconds(100));
    ExpectNoopWorks(*pool);
    ASSERT_EQ(pool->idle_worker_pids().size(), 1u);
    EXPECT_NE(pool->idle_worker_pids()[0], pid);
  }
}

TEST(WorkerPool, AWorkerKilledWhileTakingABigRequestFailsNothingButThatWorker) {
  auto pool = StartPool(Options(1));
  ASSERT_NE(pool, nullptr);
  const std::string request = NoopRequest(std::string(20u << 20, 'z'));
  for (int delay_ms : {1, 5, 20}) {
    const int pid = pool->idle_worker_pids().at(0);
    std::thread killer([&] {
      std::this_thread::sleep_for(milliseconds(delay_ms));
      kill(pid, SIGKILL);
    });
    // The pool's write meets a closed pipe (EPIPE, not SIGPIPE: this process must survive). If the
    // worker had not started the request it goes to a new worker; if it had, it failed.
    WorkOutcome out = RunOn(*pool, "test_noop", request);
    killer.join();
    if (out.status.ok()) {
      EXPECT_TRUE(out.result == request);
    } else {
      EXPECT_EQ(out.status.message(), "plugin 'test_noop' crashed: SIGKILL (signal 9)");
    }
    ExpectNoopWorks(*pool);
  }
}

TEST(WorkerPool, TwoRequestsOnTwoWorkersRunInParallel) {
  auto pool = StartPool(Options(2));
  ASSERT_NE(pool, nullptr);
  constexpr double kSleepS = 1.0;
  const auto start = Clock::now();
  WorkOutcome a, b;
  std::thread ta([&] { a = RunOn(*pool, "test_sleep", SleepRequest(1000)); });
  std::thread tb([&] { b = RunOn(*pool, "test_sleep", SleepRequest(1000)); });
  ta.join();
  tb.join();
  const double wall = SecondsSince(start);
  EXPECT_TRUE(a.status.ok()) << a.status.ToString();
  EXPECT_TRUE(b.status.ok()) << b.status.ToString();
  EXPECT_GE(wall, kSleepS);
  EXPECT_LT(wall, 1.8 * kSleepS) << "the two requests did not overlap";
}

TEST(WorkerPool, NeverRunsMoreThanItsWorkersAtOnce) {
  auto pool = StartPool(Options(2));
  ASSERT_NE(pool, nullptr);
  std::atomic<int> max_busy{0};
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&] {
      WorkOutcome out = RunOn(*pool, "test_sleep", SleepRequest(400, 50), milliseconds(0),
                              [&](double, int64_t, double, std::string_view) {
                                int seen = pool->busy();
                                int prev = max_busy.load();
                                while (seen > prev && !max_busy.compare_exchange_weak(prev, seen)) {
                                }
                              });
      EXPECT_TRUE(out.status.ok()) << out.status.ToString();
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(max_busy.load(), 2);
  EXPECT_GE(SecondsSince(start), 0.8);  // four 0.4 s jobs, two at a time
}

TEST(WorkerPool, LibrariesThatCannotBeLoadedAreRefusedWithTheirReason) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("refused_plugins_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(SERVOTUNE_REFUSED_PLUGIN_DIR "/servotune_test_wrong_api.so",
                dir / "servotune_test_wrong_api.so");
  fs::copy_file(SERVOTUNE_TEST_PLUGIN_DIR "/servotune_test_noop.so",
                dir / "servotune_test_noop.so");
  { std::ofstream(dir / "servotune_garbage.so") << "this is not an ELF file"; }

  std::vector<std::string> events;
  WorkerPoolOptions options = Options(1, dir.string());
  options.log = [&](const std::string& e) { events.push_back(e); };
  auto pool = StartPool(options);
  ASSERT_NE(pool, nullptr);
  ASSERT_EQ(pool->plugins().size(), 1u);
  EXPECT_EQ(pool->plugins()[0].name, "test_noop");
  ASSERT_EQ(pool->refused().size(), 2u);
  std::map<std::string, std::string> reasons;
  for (const auto& [path, reason] : pool->refused()) reasons[fs::path(path).filename()] = reason;
  const std::string wrong_api = reasons["servotune_test_wrong_api.so"];
  EXPECT_NE(wrong_api.find("plugin API version 999"), std::string::npos) << wrong_api;
  EXPECT_NE(wrong_api.find("test_wrong_api"), std::string::npos) << wrong_api;
  EXPECT_FALSE(reasons["servotune_garbage.so"].empty());
  int logged = 0;
  for (const auto& e : events) logged += e.find("refused") != std::string::npos;
  EXPECT_EQ(logged, 2);
  ExpectNoopWorks(*pool);
  pool.reset();
  fs::remove_all(dir);
}

TEST(WorkerPool, AMissingWorkerExecutableFailsStartWithItsPath) {
  WorkerPoolOptions options = Options();
  options.worker_executable = "/nonexistent/servotune-worker";
  auto pool = WorkerPool::Start(options);
  ASSERT_FALSE(pool.ok());
  EXPECT_EQ(pool.status().field(), "worker_executable");
  EXPECT_NE(pool.status().message().find("/nonexistent/servotune-worker"), std::string::npos)
      << pool.status().message();
  options = Options(0);
  EXPECT_EQ(WorkerPool::Start(options).status().field(), "workers");
}

}  // namespace
}  // namespace servotune::server
