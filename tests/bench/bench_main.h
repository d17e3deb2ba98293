// The main() of the solver benchmarks: the worker's heap policy (sdk/memory.h: repeated solves
// reuse their memory, as they do in servotune-worker), then Google Benchmark as BENCHMARK_MAIN runs
// it.
#pragma once

#include <benchmark/benchmark.h>

#include "servotune/sdk/memory.h"

namespace servotune::bench {

// 0, or 1 for an unrecognised argument.
inline int RunBenchmarks(int argc, char** argv) {
  servotune::RetainFreedMemory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace servotune::bench
