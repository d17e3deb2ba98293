// CSV reading speed: the HDD benchmark's 25 101-line files (DESIGN.md §3.2 reads 9 cases, plus
// disturbance data, per request), and interpolation of a 2x2 FRF onto a 1000-point grid.
#include <benchmark/benchmark.h>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/frf_io.h"

namespace {

using namespace servotune::frf;

void BM_ReadHddCsv(benchmark::State& state) {
  const std::string path = "/work/shared/data/hdd_benchmark/frf_case1.csv";
  for (auto _ : state) {
    auto channels = ReadComplexCsv(path);
    if (!channels.ok()) state.SkipWithError(channels.status().ToString().c_str());
    benchmark::DoNotOptimize(channels);
  }
  state.SetItemsProcessed(state.iterations() * 25101);
}
BENCHMARK(BM_ReadHddCsv)->Unit(benchmark::kMillisecond);

void BM_Interpolate2x2(benchmark::State& state) {
  Frf frf(Eigen::ArrayXd::LinSpaced(25101, 100.0, 25200.0), 2, 2);
  frf.values = Eigen::ArrayXXcd::Random(25101, 4);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(1000, 150.0, 25000.0);
  for (auto _ : state) benchmark::DoNotOptimize(Interpolate(frf, grid));
}
BENCHMARK(BM_Interpolate2x2)->Unit(benchmark::kMillisecond);

void BM_Multiply2x2(benchmark::State& state) {
  Frf a(Eigen::ArrayXd::LinSpaced(25101, 100.0, 25200.0), 2, 2);
  a.values = Eigen::ArrayXXcd::Random(25101, 4);
  for (auto _ : state) benchmark::DoNotOptimize(Multiply(a, a));
}
BENCHMARK(BM_Multiply2x2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
