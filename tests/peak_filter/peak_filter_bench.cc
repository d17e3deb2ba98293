// peak_filter timings on the scan-stage fixture (1000 log-spaced points, 1-500 Hz), native
// backend, logs omitted, the requests parsed once outside the timing:
//   BM_XAxisBisection  one axis' full bisection with its CCPs (peak_filter::DesignAxis) on the
//                      x-axis problem (L0, |d|, lambda in the band, the filter bases, built here)
//   BM_XAxis, BM_SixAxes  the whole plugin method (validation, the designs, the MIMO evaluation
//                      with every filter: two characteristic-loci sweeps, S_w, e_w; the result)
// Budget (issue 5): one axis < 20 ms, six axes < 100 ms.
//   build-*/tests/peak_filter/peak_filter_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "axis_design.h"
#include "peak_filter.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/margins.h"

namespace {

servotune::v1::PeakFilterRequest Load(const char* name) {
  servotune::v1::PeakFilterRequest request;
  const servotune::Status s =
      servotune::ReadJsonFile(std::string(PEAK_FILTER_DATA) + "/" + name, &request);
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    std::abort();
  }
  request.set_omit_log(true);
  return request;
}

void Run(benchmark::State& state, const servotune::v1::PeakFilterRequest& request) {
  servotune::v1::PeakFilterResult result;
  for (auto _ : state) {
    const servotune::Status s = servotune::peak_filter::DesignPeakFilters(request, &result);
    if (!s.ok() || !result.outcome().feasible()) state.SkipWithError("design failed");
    benchmark::DoNotOptimize(result);
  }
  int ccp = 0, conic = 0;
  for (const auto& axis : result.axes()) {
    for (const auto& step : axis.bisection()) ccp += step.ccp_iterations();
    conic += axis.solver().iterations();
  }
  state.counters["axes"] = result.axes_size();
  state.counters["ccp_iterations"] = ccp;
  state.counters["ipm_iterations"] = conic;
}

// The x axis' problem as the plugin builds it (peak_filter.cc), from the SDK.
servotune::peak_filter::AxisProblem XAxisProblem(const servotune::v1::PeakFilterRequest& r) {
  using namespace servotune;
  const frf::Frf P = *frf::FromProto(r.plant());
  const frf::Frf C = *frf::FromProto(r.controller());
  const frf::Frf e = *frf::FromProto(r.error_spectrum());
  const int K = P.points(), n = P.outputs;
  peak_filter::AxisProblem p;
  p.freq_hz = P.freq_hz;
  p.loop = P.entry(0, 0) * C.entry(0, 0);
  Eigen::ArrayXcd d = e.entry(0, 0);  // (I + P C) e, row x (C diagonal)
  for (int m = 0; m < n; ++m) d += P.entry(0, m) * C.entry(m, m) * e.entry(m, 0);
  p.disturbance_abs = d.abs();
  p.circle = *mimo::MarginCircleFrom(4.0, 20.0);
  const double fc = mimo::SisoMargins(p.freq_hz, p.loop)->gain_crossings.at(0).freq_hz;
  const Eigen::ArrayXd lambda = *mimo::InteractionIndex(P);
  p.interaction = (p.freq_hz >= fc / 2 && p.freq_hz < 2 * fc).select(lambda, 0.0);
  Eigen::Index peak = 0;
  e.entry(0, 0).abs().maxCoeff(&peak);
  p.bases = *lti::PeakFilter::AffineBases(p.freq_hz[peak], p.freq_hz, r.sample_time_s());
  (void)K;
  return p;
}

void BM_XAxisBisection(benchmark::State& state) {
  static const auto problem = XAxisProblem(Load("peak_filter_request.json"));
  servotune::peak_filter::AxisOptions options;
  options.keep_ccp_reports = false;
  servotune::peak_filter::AxisDesign design;
  for (auto _ : state) {
    auto result = servotune::peak_filter::DesignAxis(problem, options);
    if (!result.ok() || !result->feasible) state.SkipWithError("design failed");
    design = *result;
  }
  int ccp = 0;
  for (const auto& step : design.bisection) ccp += step.ccp_iterations;
  state.counters["alpha"] = design.alpha;
  state.counters["trials"] = static_cast<double>(design.bisection.size());
  state.counters["ccp_iterations"] = ccp;
  state.counters["conic_solves"] = design.conic_solves;
  state.counters["ipm_iterations"] = design.solver_iterations;
}
BENCHMARK(BM_XAxisBisection)->Unit(benchmark::kMillisecond);

void BM_XAxis(benchmark::State& state) {
  static const auto request = Load("peak_filter_request.json");
  Run(state, request);
}
BENCHMARK(BM_XAxis)->Unit(benchmark::kMillisecond);

void BM_SixAxes(benchmark::State& state) {
  static const auto request = Load("peak_filter_request_all_axes.json");
  Run(state, request);
}
BENCHMARK(BM_SixAxes)->Unit(benchmark::kMillisecond);

// One convexified subproblem (the first step of the alpha = 3e6 trial from the initial filter) on
// every stride-th grid point: what one conic solve of the CCP costs against its size.
void BM_Subproblem(benchmark::State& state) {
  using namespace servotune;
  static const auto problem = XAxisProblem(Load("peak_filter_request.json"));
  static const auto constraints = *peak_filter::AxisConstraints::Build(problem);
  peak_filter::AlphaFeasibility feasibility(constraints, 3e6, Eigen::Vector2d(1e-2, 1e-3));
  std::vector<int> points;
  for (int k = 0; k < constraints.grid_size(); k += static_cast<int>(state.range(0)))
    points.push_back(k);
  Eigen::VectorXd x(3);
  x << 1e-2, 1e-3, feasibility.StartingSlack();
  conic::Problem subproblem(3);
  if (!feasibility.ConvexifyOnPoints(x, points, &subproblem).ok()) std::abort();
  conic::Options options;
  options.feasibility_tolerance = options.gap_tolerance = 1e-6;
  conic::Solution solution;
  conic::Summary summary;
  for (auto _ : state) conic::Solve(options, subproblem, &solution, &summary);
  state.counters["cones"] = subproblem.num_cones();
  state.counters["ipm_iterations"] = summary.iterations;
}
BENCHMARK(BM_Subproblem)->Arg(100)->Arg(20)->Arg(5)->Arg(1)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
