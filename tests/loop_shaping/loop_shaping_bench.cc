// loop_shaping benchmark against Octave's ncfsyn in the same run (issue 18), on the bundled 3x3
// stage with 12 modes (deploy/examples/loop_shaping_request.json):
//  - the whole design (both weightings, syntheses, discrete forms, poles, FRFs on ~3000 points and
//    on the measured FRF) against Octave forming, balancing and synthesising both designs;
//  - the synthesis alone (P_s = W_2 P W_1 and NcfSynthesis) against prescale + ncfsyn;
//  - the Riccati solves alone (control and filter equation of the shaped plant) against two
//    care() calls on the same balanced shaped plant.
// Octave's times are medians measured inside Octave with tic/toc (ncfsyn_reference.m), so its
// start-up is not counted; ours are medians of as many repeats.
//
//   build/tests/loop_shaping/loop_shaping_bench [repeats, default 20]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "loop_shaping.h"
#include "modal_plant.h"
#include "ncf_synthesis.h"
#include "octave_reference.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/memory.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/riccati/care.h"

namespace servotune::loop_shaping {
namespace {

using Clock = std::chrono::steady_clock;

template <typename F>
double MedianSeconds(int repeats, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const Clock::time_point start = Clock::now();
    f();
    t.push_back(std::chrono::duration<double>(Clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

lti::StateSpace FromProto(const v1::LoopShapingStateSpace& p) {
  return {*ReadRealMatrix(p.a(), "a"), *ReadRealMatrix(p.b(), "b"), *ReadRealMatrix(p.c(), "c"),
          *ReadRealMatrix(p.d(), "d"), p.sample_time_s()};
}

int Run(int repeats) {
  v1::LoopShapingRequest request;
  if (Status s = ReadJsonFile(
          std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/loop_shaping_request.json",
          &request);
      !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  v1::LoopShapingResult result;
  const double whole = MedianSeconds(std::max(repeats / 4, 3), [&] {
    result.Clear();
    if (!Design(request, &result).ok()) std::abort();
  });
  const lti::StateSpace plant = ReadModalPlant(request.modes())->Realisation();
  std::vector<testing::OctaveDesignInput> designs;
  double synthesis = 0.0, riccati = 0.0;
  NcfOptions options;
  options.gamma_factor = result.gamma_factor();
  for (const v1::LoopShapingDesign* d : {&result.classical(), &result.multivariable()}) {
    const lti::StateSpace w1 = FromProto(d->w1()), w2 = FromProto(d->w2());
    designs.push_back({d->name(), plant, w1, w2});
    synthesis += MedianSeconds(repeats, [&] {
      const lti::StateSpace ps = *lti::Series(*lti::Series(w1, plant), w2);
      NcfSummary summary;
      if (!NcfSynthesis(ps, options, &summary).ok()) std::abort();
    });
    // The two equations of NcfSynthesis (D = 0: A_r = A, G = B B^T, Q = C^T C), balanced.
    const lti::StateSpace ps = lti::BalanceStates(FromProto(d->shaped_plant())).model;
    const Eigen::MatrixXd g = ps.B * ps.B.transpose(), q = ps.C.transpose() * ps.C;
    riccati += MedianSeconds(repeats, [&] {
      if (!riccati::SolveCare(ps.A, g, q).ok() || !riccati::SolveCare(ps.A.transpose(), q, g).ok())
        std::abort();
    });
  }
  const std::string dir = std::filesystem::temp_directory_path() / "loop_shaping_bench";
  std::filesystem::create_directories(dir);
  const Eigen::ArrayXd grid = Eigen::ArrayXd::LinSpaced(10, 1.0, 1000.0);
  auto octave = testing::RunOctaveNcfsyn(dir, designs, result.gamma_factor(), grid, repeats);
  if (!octave.ok()) {
    std::fprintf(stderr, "%s\n", octave.status().ToString().c_str());
    return 1;
  }
  double octave_synthesis = 0.0, octave_care = 0.0;
  for (const testing::OctaveDesignOutput& o : *octave) {
    octave_synthesis += o.ncfsyn_time_s;
    octave_care += o.care_time_s;
  }
  std::printf(
      "loop_shaping, 3x3 stage with %d modes (P: %d states, P_s: %d and %d states), "
      "medians of %d repeats, both designs\n",
      request.modes_size(), plant.states(), result.classical().shaped_plant().a().rows(),
      result.multivariable().shaped_plant().a().rows(), repeats);
  std::printf("  %-44s %10s %10s %8s\n", "", "servotune", "Octave", "ratio");
  std::printf("  %-44s %8.2f ms %8.2f ms %8.2f\n", "Riccati solves (2 CARE per design)",
              1e3 * riccati, 1e3 * octave_care, octave_care / riccati);
  std::printf("  %-44s %8.2f ms %8.2f ms %8.2f\n", "synthesis (P_s, balance, NCF controller)",
              1e3 * synthesis, 1e3 * octave_synthesis, octave_synthesis / synthesis);
  std::printf("  %-44s %8.2f ms %8.2f ms %8.2f\n", "whole design vs Octave's synthesis only",
              1e3 * whole, 1e3 * octave_synthesis, octave_synthesis / whole);
  std::printf("  (ratio = Octave time / servotune time; > 1: servotune is faster)\n");
  return 0;
}

}  // namespace
}  // namespace servotune::loop_shaping

int main(int argc, char** argv) {
  servotune::RetainFreedMemory();
  return servotune::loop_shaping::Run(argc > 1 ? std::atoi(argv[1]) : 20);
}
