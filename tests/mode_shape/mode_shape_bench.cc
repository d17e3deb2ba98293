// mode_shape benchmarks: the mode-shape search (GA population 100 x 20 generations, then
// Nelder-Mead) for the three modes of the 2x2 beam and the four of the 6x6 beam, each on the
// background-removed lines of the plugin's default (9 lines), and the whole 2x2 design.
//
//   build-*/tests/mode_shape/mode_shape_bench
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "mode_shape.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"

namespace servotune::mode_shape {
namespace {

const std::string kData = std::string(SERVOTUNE_SOURCE_DIR) + "/tests/data/mode_shape/";

v1::ModeShapeRequest Request(const std::string& name) {
  v1::ModeShapeRequest request;
  if (!ReadJsonFile(kData + name, &request).ok()) std::abort();
  return request;
}

// The costs the plugin builds for the modes of a fixture (at the given target frequencies).
std::vector<ModeShapeCost> Costs(const v1::ModeShapeRequest& request,
                                 const std::vector<double>& targets) {
  const frf::Frf plant = *frf::FromProto(request.plant());
  Eigen::ArrayXd norm(plant.points());
  for (int k = 0; k < plant.points(); ++k) norm(k) = plant.at(k).norm();
  std::vector<ModeShapeCost> costs;
  for (double f : targets) {
    const ModeLines lines = SelectLines(plant.freq_hz, norm, f, 9);
    std::vector<Eigen::MatrixXcd> at;
    for (int k : lines.index) at.push_back(plant.at(k));
    costs.emplace_back(RemoveBackground(at), Side::kInput);
  }
  return costs;
}

void SearchModes(benchmark::State& state, const std::vector<ModeShapeCost>& costs) {
  ModeShapeOptions options;
  double total = 0.0;
  int evaluations = 0;
  for (auto _ : state) {
    for (const auto& cost : costs) {
      const ModeShapeEstimate e = EstimateModeShape(cost, options);
      total += e.cost;
      evaluations = e.search.evaluations + e.refinement.evaluations;
      benchmark::DoNotOptimize(total);
    }
  }
  state.counters["modes"] = static_cast<double>(costs.size());
  state.counters["evaluations_per_mode"] = evaluations;
}

void BM_ThreeModes2x2(benchmark::State& state) {
  SearchModes(state, Costs(Request("beam_2x2_request.json"), {99.0, 179.0, 286.5}));
}
BENCHMARK(BM_ThreeModes2x2)->Unit(benchmark::kMillisecond);

void BM_FourModes6x6(benchmark::State& state) {
  const v1::ModeShapeRequest request = Request("beam_6x6_request.json");
  SearchModes(state, Costs(request, {request.mode_frequencies_hz().begin(),
                                     request.mode_frequencies_hz().end()}));
}
BENCHMARK(BM_FourModes6x6)->Unit(benchmark::kMillisecond);

// One J evaluation (the GA's inner loop).
void BM_CostEvaluation2x2(benchmark::State& state) {
  const auto costs = Costs(Request("beam_2x2_request.json"), {179.0});
  Eigen::VectorXd theta(1);
  theta << 0.3;
  for (auto _ : state) {
    theta(0) += 1e-9;
    benchmark::DoNotOptimize(costs[0](theta));
  }
}
BENCHMARK(BM_CostEvaluation2x2);

void BM_CostEvaluation6x6(benchmark::State& state) {
  const auto costs = Costs(Request("beam_6x6_request.json"), {272.9});
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(5, 0.2);
  for (auto _ : state) {
    theta(0) += 1e-9;
    benchmark::DoNotOptimize(costs[0](theta));
  }
}
BENCHMARK(BM_CostEvaluation6x6);

// The whole 2x2 design: mode detection, three searches, notch tuning, conventional design.
void BM_Design2x2(benchmark::State& state) {
  const v1::ModeShapeRequest request = Request("beam_2x2_request.json");
  for (auto _ : state) {
    v1::ModeShapeResult result;
    if (!Design(request, &result).ok()) state.SkipWithError("design failed");
    benchmark::DoNotOptimize(result.loci_distance_after());
  }
}
BENCHMARK(BM_Design2x2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace servotune::mode_shape

BENCHMARK_MAIN();
