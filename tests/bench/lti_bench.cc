// lti on the sizes the plugins use: the resonant filter's bases and cascade on the HDD grid
// (8 terms, 25 101 points, T_s = 1/50400, DESIGN.md §3.2), cascade filtering of a long signal
// (simulation), and ZOH of a modal plant (ILC simulator).
#include <benchmark/benchmark.h>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/state_space.h"

namespace {

using namespace servotune::lti;

constexpr double kHddSampleTime = 1.0 / 50400.0;

ResonantFilter HddFilter() {
  const double f[] = {1150.0, 2300.0, 3470.0, 5200.0, 7800.0, 11000.0, 15500.0, 21000.0};
  ResonantFilter filter;
  for (int i = 0; i < 8; ++i) filter.terms.push_back({f[i], 0.05, 0.1, -0.05});
  return filter;
}

Eigen::ArrayXd HddGrid() { return Eigen::ArrayXd::LinSpaced(25101, 100.0, 25200.0); }

void BM_ResonantBasesHddGrid(benchmark::State& state) {
  const ResonantFilter filter = HddFilter();
  const Eigen::ArrayXd grid = HddGrid();
  for (auto _ : state) benchmark::DoNotOptimize(filter.Bases(grid, kHddSampleTime));
  state.SetItemsProcessed(state.iterations() * grid.size() * 8);
}
BENCHMARK(BM_ResonantBasesHddGrid)->Unit(benchmark::kMillisecond);

void BM_ResonantDiscrete(benchmark::State& state) {
  const ResonantFilter filter = HddFilter();
  for (auto _ : state) benchmark::DoNotOptimize(filter.Discrete(kHddSampleTime));
}
BENCHMARK(BM_ResonantDiscrete)->Unit(benchmark::kMicrosecond);

void BM_CascadeEvaluateHddGrid(benchmark::State& state) {
  const BiquadCascade cascade = *HddFilter().Discrete(kHddSampleTime);
  const Eigen::ArrayXd grid = HddGrid();
  for (auto _ : state) benchmark::DoNotOptimize(cascade.Evaluate(grid));
  state.SetItemsProcessed(state.iterations() * grid.size());
}
BENCHMARK(BM_CascadeEvaluateHddGrid)->Unit(benchmark::kMillisecond);

void BM_CascadeFilterSignal(benchmark::State& state) {
  const BiquadCascade cascade = *HddFilter().Discrete(kHddSampleTime);
  const Eigen::VectorXd x = Eigen::VectorXd::Random(100000);
  for (auto _ : state) benchmark::DoNotOptimize(cascade.Filter(x));
  state.SetItemsProcessed(state.iterations() * x.size());
}
BENCHMARK(BM_CascadeFilterSignal)->Unit(benchmark::kMillisecond);

void BM_ZohModalPlant(benchmark::State& state) {
  // 10 modes (20 states), 2 inputs: the block exponential is 22 x 22.
  const int modes = 10;
  StateSpace plant;
  plant.A = Eigen::MatrixXd::Zero(2 * modes, 2 * modes);
  for (int i = 0; i < modes; ++i) {
    const double w = 2.0 * 3.14159 * (5.0 + 40.0 * i), zeta = 0.02;
    plant.A(2 * i, 2 * i + 1) = 1.0;
    plant.A(2 * i + 1, 2 * i) = -w * w;
    plant.A(2 * i + 1, 2 * i + 1) = -2.0 * zeta * w;
  }
  plant.B = Eigen::MatrixXd::Random(2 * modes, 2);
  plant.C = Eigen::MatrixXd::Random(2, 2 * modes);
  plant.D = Eigen::MatrixXd::Zero(2, 2);
  for (auto _ : state) benchmark::DoNotOptimize(ZohDiscretize(plant, 1.0 / 128.0));
}
BENCHMARK(BM_ZohModalPlant)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
