// ilc benchmarks (issue 8): one basis-function update (N = 1024, 2x2 full structure, 4 bases) and
// one lifted update (N = 8192, 2 axes, CHOLMOD on the banded M). Model: the suspended beam's
// diagonal rigid-body update model (2 kg, 0.2 kg m^2) with PD feedback at 128 Hz.
//   build-ilc/tests/ilc/ilc_bench --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "basis_update.h"
#include "ilc.h"
#include "lifted_update.h"
#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/filters.h"

namespace servotune::ilc {
namespace {

constexpr double kTs = 1.0 / 128;

std::vector<ProcessSensitivity> BeamModel() {
  std::vector<ProcessSensitivity> model;
  for (double mass : {2.0, 0.2}) {
    auto pid = lti::PidController::FromCrossover(5.0, 1.0 / (mass * std::pow(2 * M_PI * 5.0, 2)),
                                                 3.0, 3.0, 0.0);
    auto k = pid->Discrete(kTs);
    auto plant = ProcessSensitivity::RigidBody(mass, 0.0, 0.0, kTs);
    model.push_back(*ProcessSensitivity::Create(*plant, *k, "axis"));
  }
  return model;
}

std::vector<ReferenceSamples> References(int n) {
  std::vector<ReferenceSamples> reference(2, ReferenceSamples::Zero(n, 4));
  for (int k = 0; k < n; ++k) {
    const double t = k * kTs;
    reference[0].row(k) << std::sin(t), std::cos(t), -std::sin(t), -std::cos(t);
    reference[1].row(k) << 0.1 * std::sin(2 * t), 0.2 * std::cos(2 * t), -0.4 * std::sin(2 * t),
        -0.8 * std::cos(2 * t);
  }
  return reference;
}

Eigen::MatrixXd RandomError(int n) {
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1e-5);
  Eigen::MatrixXd e(2, n);
  for (int i = 0; i < 2 * n; ++i) e(i % 2, i / 2) = g(rng);
  return e;
}

void BM_BasisUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<ProcessSensitivity> model = BeamModel();
  const auto parameters = Parameterization(Structure::kFull, 2, 4);
  const Weights w{
      Eigen::Vector2d::Ones(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Constant(1e-9), {}, {}};
  const Eigen::MatrixXd e = RandomError(n);
  const Eigen::VectorXd theta = Eigen::VectorXd::Zero(16);
  const std::vector<ReferenceSamples> reference = References(n);
  for (auto _ : state) {
    // Basis functions (multirate ZOH) + SG Psi + normal equations + (5.38).
    auto basis = MakeBasisFunctions(reference, {0, 1, 2, 4}, Differentiator::kMultirateZoh, kTs);
    auto update = UpdateParameters(parameters, *basis, model, w, theta, e, {});
    benchmark::DoNotOptimize(update->theta.data());
  }
}
BENCHMARK(BM_BasisUpdate)->Arg(1024)->Unit(benchmark::kMicrosecond);

// The same update as the plugin runs it: request validation, basis functions, update and the
// result message (names, units, u_ff, predicted error, Psi, report).
void BM_DesignRequest(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  v1::IlcRequest request;
  request.set_sample_time_s(kTs);
  request.set_structure("full");
  for (const char* b : {"position", "velocity", "acceleration", "snap"}) request.add_basis(b);
  request.mutable_weights()->add_feedforward_change(1e-9);
  const std::vector<ReferenceSamples> reference = References(n);
  request.mutable_reference()->set_orders(4);
  request.mutable_reference()->set_samples(n);
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < n; ++k) {
      for (int m = 0; m < 4; ++m) request.mutable_reference()->add_data(reference[o](k, m));
    }
  }
  const Eigen::MatrixXd e = RandomError(n);
  request.mutable_error()->set_rows(2);
  request.mutable_error()->set_cols(n);
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < n; ++k) request.mutable_error()->add_data(e(o, k));
  }
  for (double mass : {2.0, 0.2}) {
    v1::IlcAxisModel* axis = request.mutable_model()->add_axes();
    axis->set_mass(mass);
    auto pid = lti::PidController::FromCrossover(5.0, 1.0 / (mass * std::pow(2 * M_PI * 5.0, 2)),
                                                 3.0, 3.0, 0.0);
    lti::ToProto(*pid->Discrete(kTs), axis->mutable_feedback());
  }
  v1::IlcResult result;
  for (auto _ : state) {
    const Status s = Design(request, &result);
    benchmark::DoNotOptimize(s.ok());
  }
}
BENCHMARK(BM_DesignRequest)->Arg(1024)->Unit(benchmark::kMicrosecond);

void BM_LiftedUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double tolerance = std::pow(10.0, -static_cast<double>(state.range(1)));  // band_tolerance
  const std::vector<ProcessSensitivity> model = BeamModel();
  const Weights w{
      Eigen::Vector2d::Ones(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Constant(1e-9), {}, {}};
  const Eigen::MatrixXd e = RandomError(n);
  const Eigen::MatrixXd f = Eigen::MatrixXd::Zero(2, n);
  int band = 0;
  for (auto _ : state) {
    auto update = UpdateLifted(model, w, f, e, tolerance);
    band = update->bandwidth[0];
    benchmark::DoNotOptimize(update->feedforward.data());
  }
  state.counters["bandwidth"] = band;
}
// Args: N, -log10(band_tolerance) (8: the plugin's default).
BENCHMARK(BM_LiftedUpdate)
    ->Args({8192, 8})
    ->Args({8192, 10})
    ->Args({8192, 13})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace servotune::ilc

BENCHMARK_MAIN();
