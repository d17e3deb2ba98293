// The CCP engine on a resonant-filter-like design over 2.3e5 grid points (10 plant cases x 23 000
// frequencies), with frequency-grid screening of every convex subproblem against the same run on
// the full grid. Run: build-*/tests/bench/ccp_bench
//
// The problem (DESIGN.md §3.2 in miniature): loops L_c = G_c F(theta), F = 1 + sum_i theta_i B_i
// with resonant bases B at 3 and 7 kHz (zeta 0.05; continuous time, s = j 2 pi f); variables x =
// (theta_1..theta_4, gamma). maximise gamma s.t., at every point k of every case,
//   gamma <= |(1 + L_k) / d_k|      (6.14b, concave side linearised from below),
//   |1 + L_k| >= r_m                (6.14d, linearised likewise; r_m = 0.9 min |1 + G|, as the
//                                    given loop has less than the 6 dB margin somewhere),
//   |G_k (F_k - 1)| <= 1            (a convex cone, kept exact, standing in for the stroke bound).
#include <benchmark/benchmark.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "bench_main.h"
#include "servotune/sdk/ccp/ccp.h"

namespace servotune::ccp {
namespace {

using Eigen::ArrayXcd;
using Eigen::ArrayXd;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

constexpr int kCases = 10, kFrequencies = 23000, kPoints = kCases * kFrequencies, kTheta = 4;

class ResonantDesign : public Convexification {
 public:
  ResonantDesign() : G_(kPoints), d_(kPoints), GB_(kPoints, kTheta) {
    const double w_c = 2 * std::numbers::pi * 1000, w_p = 2 * std::numbers::pi * 300;
    const double filters_hz[2] = {3000, 7000};
    for (int c = 0; c < kCases; ++c) {
      for (int f = 0; f < kFrequencies; ++f) {
        const int k = c * kFrequencies + f;
        const double hz = 100.0 + f;
        const cd s(0, 2 * std::numbers::pi * hz);
        G_[k] = (0.9 + 0.02 * c) * 1.2 * w_c * w_c / (s * (s + 2 * 0.7 * w_p));
        d_[k] =
            1 + 20 / (1 + std::pow((hz - 3000) / 50, 2)) + 10 / (1 + std::pow((hz - 7000) / 80, 2));
        for (int i = 0; i < 2; ++i) {
          const double w = 2 * std::numbers::pi * filters_hz[i], zeta = 0.05;
          const cd den = s * s + 2 * zeta * w * s + w * w;
          GB_(k, 2 * i) = G_[k] * 2.0 * zeta * w * s / den;
          GB_(k, 2 * i + 1) = G_[k] * w * w / den;
        }
      }
    }
    margin_ = 0.9 * (1.0 + G_.array()).abs().minCoeff();
  }

  int num_variables() const override { return kTheta + 1; }
  VectorXd Start() {
    VectorXd x = VectorXd::Zero(kTheta + 1);
    x[kTheta] = -Objective(x);
    return x;
  }
  ArrayXcd OnePlusL(const VectorXd& x) const {
    return (1.0 + G_.array()) + (GB_ * x.head(kTheta).cast<cd>()).array();
  }
  // f = -min_k |(1 + L_k) / d_k|: the worst error, as a quantity to minimise.
  double Objective(const VectorXd& x) override {
    return -(OnePlusL(x).abs() / d_.array()).minCoeff();
  }
  double Violation(const VectorXd& x) override {
    const double margin = (margin_ - OnePlusL(x).abs()).maxCoeff();
    const double cone = ((GB_ * x.head(kTheta).cast<cd>()).array().abs() - 1.0).maxCoeff();
    return std::max({0.0, margin, cone});
  }

  int grid_size() const override { return use_grid ? kPoints : 0; }
  Status Convexify(const VectorXd& x_k, conic::Problem* p) override {
    std::vector<int> all(kPoints);
    for (int k = 0; k < kPoints; ++k) all[k] = k;
    return ConvexifyOnPoints(x_k, all, p);
  }
  Status ConvexifyOnPoints(const VectorXd& x_k, std::span<const int> points,
                           conic::Problem* p) override {
    VectorXd c = VectorXd::Zero(kTheta + 1);
    c[kTheta] = -1;  // maximise gamma
    p->SetObjective(c);
    const ArrayXcd w0 = OnePlusL(x_k);
    const int m = static_cast<int>(points.size());
    MatrixXd G = MatrixXd::Zero(2 * m, kTheta + 1);
    VectorXd h(2 * m);
    MatrixXcd A = MatrixXcd::Zero(m, kTheta + 1);
    for (int i = 0; i < m; ++i) {
      const int k = points[i];
      const cd u = std::conj(w0[k]) / std::abs(w0[k]);  // conj(w0)/|w0|, the same for both rows
      // (6.15b): gamma - Re(u (1 + L(theta))) / |d| <= 0.
      G.row(2 * i).head(kTheta) = -(u * GB_.row(k)).real() / d_[k];
      G(2 * i, kTheta) = 1.0;
      h[2 * i] = (u * (1.0 + G_[k])).real() / d_[k];
      // r_m - Re(u (1 + L(theta))) <= 0.
      G.row(2 * i + 1).head(kTheta) = -(u * GB_.row(k)).real();
      h[2 * i + 1] = (u * (1.0 + G_[k])).real() - margin_;
      A.row(i).head(kTheta) = GB_.row(k);
    }
    p->AddLinear("linearised", std::move(G), std::move(h));
    p->AddCones("filter action", Eigen::VectorXcd::Zero(m), std::move(A), VectorXd::Ones(m),
                MatrixXd::Zero(m, kTheta + 1));
    return Status::Ok();
  }
  void SubproblemViolation(const VectorXd& x_k, const VectorXd& x,
                           Eigen::Ref<VectorXd> violation) override {
    const ArrayXcd w0 = OnePlusL(x_k);
    const ArrayXcd u = w0.conjugate() / w0.abs();
    const ArrayXd projected = (u * OnePlusL(x)).real();
    const ArrayXd action = (GB_ * x.head(kTheta).cast<cd>()).array().abs();
    violation = (x[kTheta] - projected / d_.array())
                    .max(margin_ - projected)
                    .max(action - 1.0)
                    .max(0.0)
                    .matrix();
  }

  bool use_grid = true;

 private:
  Eigen::VectorXcd G_;
  Eigen::VectorXd d_;
  MatrixXcd GB_;
  double margin_ = 0.5;
};

ResonantDesign& Design() {
  static ResonantDesign design;
  return design;
}

void RunCcp(benchmark::State& state, bool screened) {
  ResonantDesign& design = Design();
  design.use_grid = screened;
  Options options;
  options.initial_trust_radius = 0.5;
  options.trust_region_scale = VectorXd::Ones(kTheta + 1);
  options.trust_region_scale[kTheta] = std::numeric_limits<double>::infinity();  // gamma is free
  Summary summary;
  VectorXd x;
  for (auto _ : state) {
    x = design.Start();
    Solve(options, design, &x, &summary);
  }
  if (summary.termination != Termination::kConverged) state.SkipWithError(summary.message.c_str());
  double points = 0;
  for (const IterationLog& e : summary.log) points += e.working_set_size;
  state.counters["ccp_iterations"] = summary.iterations;
  state.counters["s_per_iteration"] = summary.total_time_s / std::max(1, summary.iterations);
  state.counters["mean_working_set"] = screened ? points / summary.log.size() : kPoints;
  state.counters["worst_|S d|_before"] = -1 / summary.initial_objective;
  state.counters["worst_|S d|_after"] = -1 / summary.final_objective;
  state.counters["solver_s"] = summary.solver_time_s;
  state.SetLabel(summary.BriefReport());
}

void BM_CcpScreened(benchmark::State& state) { RunCcp(state, true); }
void BM_CcpFullGrid(benchmark::State& state) { RunCcp(state, false); }
BENCHMARK(BM_CcpScreened)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_CcpFullGrid)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace servotune::ccp

int main(int argc, char** argv) { return servotune::bench::RunBenchmarks(argc, argv); }
