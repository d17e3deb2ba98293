// The whole 9-case, 25 101-point resonant-filter design of the HDD benchmark (DESIGN.md §3.2):
// native backend with frequency-grid screening (the product path), the same without screening
// (every subproblem on all 903 636 constraint points), and with Ipopt (screened).
// Run: build-*/tests/resonant_filter/resonant_filter_bench [--benchmark_filter=Screened]
// (the data are read once, outside the timing; SERVOTUNE_HDD_DATA overrides the data folder).
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "hdd_benchmark.h"
#include "resonant_filter.h"

namespace servotune::resonant_filter {
namespace {

const v1::ResonantFilterRequest& Request() {
  static const v1::ResonantFilterRequest request = [] {
    const char* env = std::getenv("SERVOTUNE_HDD_DATA");
    auto r = LoadHddBenchmark(env ? env : "/work/shared/data/hdd_benchmark");
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
      std::exit(1);
    }
    r->set_omit_spectra(true);
    return *r;
  }();
  return request;
}

void RunDesign(benchmark::State& state, v1::ConicBackend backend, bool full_grid) {
  v1::ResonantFilterRequest request = Request();
  request.set_backend(backend);
  request.set_full_grid(full_grid);
  v1::ResonantFilterResult result;
  for (auto _ : state) {
    if (Status s = Design(request, &result); !s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
  }
  double points = 0, solver_s = 0;
  for (const auto& it : result.ccp_log()) {
    points += it.working_set_size();
    solver_s += it.solver_time_s();
  }
  const int iterations = std::max(1, result.ccp_iterations());
  state.counters["ccp_iterations"] = result.ccp_iterations();
  state.counters["s_per_ccp_iteration"] = result.design_time_s() / iterations;
  state.counters["solver_s"] = solver_s;
  state.counters["mean_active_points"] =
      full_grid ? 4.0 * result.grid_points() : points / std::max(1, result.ccp_log_size());
  state.counters["final_active_points"] =
      full_grid               ? 4.0 * result.grid_points()
      : result.ccp_log_size() ? result.ccp_log(result.ccp_log_size() - 1).working_set_size()
                              : 0;
  state.counters["worst_e_before_nm"] = result.worst_error_before_m() * 1e9;
  state.counters["worst_e_after_nm"] = result.worst_error_after_m() * 1e9;
  state.SetLabel(result.outcome().solver().termination());
}

void BM_DesignScreened(benchmark::State& state) {
  RunDesign(state, v1::CONIC_BACKEND_NATIVE, false);
}
void BM_DesignFullGrid(benchmark::State& state) {
  RunDesign(state, v1::CONIC_BACKEND_NATIVE, true);
}
void BM_DesignIpoptScreened(benchmark::State& state) {
  RunDesign(state, v1::CONIC_BACKEND_IPOPT, false);
}
BENCHMARK(BM_DesignScreened)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_DesignFullGrid)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_DesignIpoptScreened)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace servotune::resonant_filter

BENCHMARK_MAIN();
