// What the job store costs per request (issue 3): one request's whole life in the store, Accept ->
// MarkRunning -> Finish -> MarkPublished, for a 7 MB payload with a 7 MB result (a 9-case HDD FRF
// set) and for a 1 KB payload with a 1 KB result, with synchronous NORMAL (the server's default)
// and FULL. Counters give each step's mean in ms. The store is a real file in $TMPDIR (or /tmp),
// purged of the finished request after every iteration (not timed) so the file does not grow.
//
//   build/tests/bench/job_store_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "sqlite_job_store.h"

namespace servotune::server {
namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::string RandomBytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(rng());
  return s;
}

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void Check(benchmark::State& state, const Status& st) {
  if (!st.ok()) state.SkipWithError(st.ToString().c_str());
}

// range(0): payload and result bytes; range(1): 1 = synchronous FULL.
void BM_RequestLifecycle(benchmark::State& state) {
  const size_t bytes = static_cast<size_t>(state.range(0));
  const char* tmp = std::getenv("TMPDIR");
  const fs::path dir =
      fs::path(tmp != nullptr ? tmp : "/tmp") / ("job_store_bench_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  SqliteJobStoreOptions options;
  options.synchronous_full = state.range(1) != 0;
  auto opened = OpenSqliteJobStore((dir / "jobs.sqlite").string(), options);
  if (!opened.ok()) {
    state.SkipWithError(opened.status().ToString().c_str());
    return;
  }
  JobStore& store = **opened;

  JobRecord request;
  request.client_id = "bench";
  request.plugin = "test_noop";
  request.payload_type = "servotune.v1.TestNoopPayload";
  request.payload = RandomBytes(bytes, 1);
  const std::string result = RandomBytes(bytes, 2);

  double accept_ms = 0, running_ms = 0, finish_ms = 0, published_ms = 0;
  int64_t n = 0;
  for (auto _ : state) {
    request.request_id = "bench-" + std::to_string(n);
    auto t = Clock::now();
    auto accepted = store.Accept(request);
    accept_ms += MsSince(t);
    if (!accepted.ok()) {
      Check(state, accepted.status());
      break;
    }
    t = Clock::now();
    Check(state, store.MarkRunning(request.request_id));
    running_ms += MsSince(t);
    t = Clock::now();
    Check(state, store.Finish(request.request_id,
                              JobOutcome::Done("servotune.v1.TestNoopPayload", result)));
    finish_ms += MsSince(t);
    t = Clock::now();
    Check(state, store.MarkPublished(request.request_id));
    published_ms += MsSince(t);
    ++n;

    state.PauseTiming();
    const int64_t future = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count() +
                           1000;
    Check(state, store.PurgeFinishedBefore(future));
    state.ResumeTiming();
  }
  if (n > 0) {
    const double count = static_cast<double>(n);
    state.counters["accept_ms"] = accept_ms / count;
    state.counters["running_ms"] = running_ms / count;
    state.counters["finish_ms"] = finish_ms / count;
    state.counters["published_ms"] = published_ms / count;
  }
  state.SetBytesProcessed(n * static_cast<int64_t>(2 * bytes));
  opened->reset();
  fs::remove_all(dir);
}
BENCHMARK(BM_RequestLifecycle)
    ->ArgNames({"bytes", "full"})
    ->Args({7 << 20, 0})
    ->Args({7 << 20, 1})
    ->Args({1 << 10, 0})
    ->Args({1 << 10, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace servotune::server

BENCHMARK_MAIN();
