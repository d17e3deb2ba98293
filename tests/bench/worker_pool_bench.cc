// What the supervised worker pool costs per request (issue 3 benchmarks): the round trip of a no-op
// plugin request through servotune-worker (p50/p99), throughput with two workers, and multi-
// megabyte payloads (a 9-case HDD request is ~7 MB). The bus adds its own cost on top; this is the
// server-internal part.
//
//   build/tests/bench/worker_pool_bench --benchmark_min_time=2s
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <random>
#include <vector>

#include "servotune/v1/test_plugins.pb.h"
#include "worker_pool.h"

namespace servotune::server {
namespace {

using Clock = std::chrono::steady_clock;

WorkerPool& Pool(int workers) {
  static std::mutex mu;
  static std::unique_ptr<WorkerPool> pools[3];
  std::lock_guard<std::mutex> lock(mu);
  auto& pool = pools[workers];
  if (!pool) {
    WorkerPoolOptions options;
    options.worker_executable = SERVOTUNE_BINARY_DIR "/bin/servotune-worker";
    options.plugin_dir = SERVOTUNE_PLUGIN_DIR;
    options.workers = workers;
    auto started = WorkerPool::Start(options);
    if (!started.ok()) {
      std::fprintf(stderr, "%s\n", started.status().ToString().c_str());
      std::abort();
    }
    pool = std::move(started).value();
  }
  return *pool;
}

std::string NoopRequest(size_t bytes) {
  std::mt19937 rng(7);
  std::string data(bytes, '\0');
  for (char& c : data) c = static_cast<char>(rng());
  v1::TestNoopPayload p;
  p.set_data(std::move(data));
  return p.SerializeAsString();
}

void SetPercentiles(benchmark::State& state, std::vector<double>& latencies_us) {
  if (latencies_us.empty()) return;
  std::sort(latencies_us.begin(), latencies_us.end());
  auto at = [&](double q) {
    return latencies_us[std::min(
        latencies_us.size() - 1,
        static_cast<size_t>(q * static_cast<double>(latencies_us.size())))];
  };
  state.counters["p50_us"] = at(0.50);
  state.counters["p99_us"] = at(0.99);
}

// One request at a time on a one-worker pool: request frame out, started + result frames back, the
// plugin's parse and serialise of a 16-byte message.
void BM_NoopRoundTrip(benchmark::State& state) {
  WorkerPool& pool = Pool(1);
  const std::string request = NoopRequest(16);
  std::vector<double> latencies_us;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    WorkOutcome out = pool.Run("test_noop", request, std::chrono::milliseconds(0), {}, {});
    latencies_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (!out.status.ok()) state.SkipWithError(out.status.ToString().c_str());
  }
  SetPercentiles(state, latencies_us);
}
BENCHMARK(BM_NoopRoundTrip)->UseRealTime();

// Two callers on a two-worker pool: requests per second (items_per_second).
void BM_NoopThroughputTwoWorkers(benchmark::State& state) {
  WorkerPool& pool = Pool(2);
  const std::string request = NoopRequest(16);
  for (auto _ : state) {
    WorkOutcome out = pool.Run("test_noop", request, std::chrono::milliseconds(0), {}, {});
    if (!out.status.ok()) state.SkipWithError(out.status.ToString().c_str());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_NoopThroughputTwoWorkers)->Threads(2)->UseRealTime();

// A payload of state.range(0) bytes there and back (bytes_per_second counts both directions).
void BM_LargePayloadRoundTrip(benchmark::State& state) {
  WorkerPool& pool = Pool(1);
  const std::string request = NoopRequest(static_cast<size_t>(state.range(0)));
  std::vector<double> latencies_us;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    WorkOutcome out = pool.Run("test_noop", request, std::chrono::milliseconds(0), {}, {});
    latencies_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (!out.status.ok() || out.result.size() != request.size()) {
      state.SkipWithError("round trip failed");
    }
  }
  state.SetBytesProcessed(2 * state.iterations() * static_cast<int64_t>(request.size()));
  SetPercentiles(state, latencies_us);
}
BENCHMARK(BM_LargePayloadRoundTrip)
    ->Arg(7 << 20)
    ->Arg(20 << 20)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace servotune::server

BENCHMARK_MAIN();
