// multirate_ff benchmarks (issue 19): the design and the fine-grid evaluation of the Table 2.1
// model (eight approaches, G_c and G-hat on delta / 20, |E_r| on 40 frequencies) and of the 2x2
// two-inertia bench (five multiplicity sets designed and simulated, and the single-rate design),
// with references measured in the same run: the single-rate design alone, one fixed set, the bare
// fine-grid simulation, and scipy's independent design + evaluation of the same eight
// (multirate_ff_reference.py, interpreter start included).
//   build/tests/multirate_ff/multirate_ff_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "multirate_ff.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/lti/simulate.h"

namespace servotune::multirate_ff {
namespace {

v1::MultirateFfRequest Example(const std::string& name) {
  v1::MultirateFfRequest request;
  ReadJsonFile(std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/" + name, &request);
  return request;
}

void RunDesign(benchmark::State& state, const v1::MultirateFfRequest& request) {
  v1::MultirateFfResult result;
  for (auto _ : state) {
    if (!Design(request, &result).ok()) state.SkipWithError("design failed");
    benchmark::DoNotOptimize(result);
  }
}

void BM_Table21_EightApproaches(benchmark::State& state) {
  RunDesign(state, Example("multirate_ff_table21.json"));
}

void BM_Table21_EightApproachesWithoutGain(benchmark::State& state) {
  v1::MultirateFfRequest request = Example("multirate_ff_table21.json");
  request.set_skip_gain(true);
  RunDesign(state, request);
}

void BM_Table21_SingleRateOnly(benchmark::State& state) {
  v1::MultirateFfRequest request = Example("multirate_ff_table21.json");
  request.set_skip_gain(true);
  request.clear_approaches();
  request.add_approaches()->set_kind("single_rate");
  RunDesign(state, request);
}

void BM_TwoInertia_ChooseMultiplicities(benchmark::State& state) {
  RunDesign(state, Example("multirate_ff_two_inertia.json"));
}

void BM_TwoInertia_FixedSet(benchmark::State& state) {
  v1::MultirateFfRequest request = Example("multirate_ff_two_inertia.json");
  request.set_skip_gain(true);
  request.clear_approaches();
  v1::MultirateFfApproach* a = request.add_approaches();
  a->set_kind("multirate");
  a->add_multiplicities(2);
  a->add_multiplicities(2);
  RunDesign(state, request);
}

// The fine-grid simulation alone: the true model (order 8) driven by 35 held samples at delta/20.
void BM_FineGridSimulation(benchmark::State& state) {
  lti::StateSpace g;
  g.A = Eigen::MatrixXd::Zero(8, 8);
  g.B = Eigen::MatrixXd::Zero(8, 1);
  g.C = Eigen::MatrixXd::Zero(1, 8);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  const double f[4] = {0, 30, 89, 297}, z[4] = {0, 0.024, 0.038, 0.07},
               c[4] = {2.44, 1.1, -2.44, -1.1};
  for (int i = 0; i < 4; ++i) {
    const double w = 2 * M_PI * f[i];
    g.A(2 * i, 2 * i + 1) = 1;
    g.A(2 * i + 1, 2 * i) = -w * w;
    g.A(2 * i + 1, 2 * i + 1) = -2 * z[i] * w;
    g.B(2 * i + 1, 0) = 1;
    g.C(0, 2 * i) = c[i];
  }
  const Eigen::MatrixXd u = Eigen::MatrixXd::Random(1, 35);
  for (auto _ : state) {
    auto r = lti::SimulateHeld(g, Eigen::VectorXd::Zero(8), u, 0.01, 20);
    benchmark::DoNotOptimize(r);
  }
}

void BM_ScipyReferenceTable21(benchmark::State& state) {
  const std::string command = "/usr/bin/python3 " + std::string(SERVOTUNE_SOURCE_DIR) +
                              "/tests/multirate_ff/multirate_ff_reference.py table21 > /dev/null";
  for (auto _ : state) {
    if (std::system(command.c_str()) != 0) state.SkipWithError("python reference failed");
  }
}

BENCHMARK(BM_Table21_EightApproaches)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Table21_EightApproachesWithoutGain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Table21_SingleRateOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwoInertia_ChooseMultiplicities)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TwoInertia_FixedSet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FineGridSimulation)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScipyReferenceTable21)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace servotune::multirate_ff

BENCHMARK_MAIN();
