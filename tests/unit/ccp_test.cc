// The CCP engine, the bisection driver and frequency-grid screening on problems with known answers.
#include "servotune/sdk/ccp/ccp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <numbers>
#include <numeric>
#include <random>

#include "servotune/sdk/ccp/bisection.h"
#include "servotune/sdk/ccp/screening.h"

namespace servotune::ccp {
namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr cd I(0.0, 1.0);

// One cone |a + A x| <= b + g'x.
void AddCone(conic::Problem* p, const std::string& name, cd a, const VectorXcd& A, double b,
             const VectorXd& g) {
  p->AddCones(name, VectorXcd::Constant(1, a), A.transpose(), VectorXd::Constant(1, b),
              g.transpose());
}

// A DC program: minimise x2 s.t. |x| >= 1 (concave), |x - (0, 1/2)| <= 1 (convex). The feasible
// set is the crescent between the circles; its lowest points are where they cross, x2 = 1/4,
// x1 = +-sqrt(15)/4. CCP linearises |x| >= 1 at x_k to the half-plane (x_k / |x_k|)'x >= 1 (the
// tangent, an inner approximation), keeping the disk exact.
class Crescent : public Convexification {
 public:
  int num_variables() const override { return 2; }
  double Objective(const VectorXd& x) override { return x[1]; }
  double Violation(const VectorXd& x) override {
    return std::max({0.0, 1.0 - x.norm(), std::hypot(x[0], x[1] - 0.5) - 1.0});
  }
  Status Convexify(const VectorXd& x_k, conic::Problem* p) override {
    ++convexifications;
    p->SetObjective(Eigen::Vector2d(0, 1));
    // |x| >= 1 linearised: -(x_k/|x_k|)'x <= -1.
    p->AddLinear("outside unit circle", -(x_k / x_k.norm()).transpose(), VectorXd::Constant(1, -1));
    AddCone(p, "disk", cd(0, -0.5), Eigen::Vector2cd(1, I), 1.0, VectorXd::Zero(2));
    return Status::Ok();
  }
  int convexifications = 0;
};

TEST(Ccp, ConvergesMonotonicallyToTheOptimumOfADcProgram) {
  Crescent crescent;
  Options options;
  options.relative_tolerance = 1e-10;
  options.initial_trust_radius = 10.0;  // large: the tangent is conservative, no step is rejected
  VectorXd x = Eigen::Vector2d(0.3, 1.3);
  ASSERT_EQ(crescent.Violation(x), 0.0);
  Summary summary;
  Solve(options, crescent, &x, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  EXPECT_TRUE(summary.feasible);
  EXPECT_NEAR(x[0], std::sqrt(15.0) / 4, 1e-6);
  EXPECT_NEAR(x[1], 0.25, 1e-6);
  EXPECT_NEAR(summary.final_objective, 0.25, 1e-7);
  EXPECT_EQ(summary.initial_objective, 1.3);
  double previous = summary.initial_objective;
  for (const IterationLog& e : summary.log) {
    ASSERT_TRUE(e.accepted) << summary.FullReport();
    EXPECT_LE(e.objective, previous + 1e-15) << "iteration " << e.iteration;  // up to rounding
    EXPECT_LE(e.violation, options.feasibility_tolerance);
    previous = e.objective;
  }
  EXPECT_EQ(summary.iterations, static_cast<int>(summary.log.size()));
  EXPECT_NE(summary.FullReport().find("radius"), std::string::npos) << summary.FullReport();
}

TEST(Ccp, StopsAtTheRelativeImprovementTolerance) {
  Crescent crescent;
  Options options;
  options.initial_trust_radius = 10.0;
  VectorXd x = Eigen::Vector2d(0.3, 1.3);
  Summary summary;
  Solve(options, crescent, &x, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  // The last accepted step improved by less than 0.1 %, none before it did.
  const IterationLog& last = summary.log.back();
  EXPECT_LE(last.actual_decrease, 1e-3 * std::abs(last.objective + last.actual_decrease));
  for (size_t i = 0; i + 1 < summary.log.size(); ++i) {
    const IterationLog& e = summary.log[i];
    EXPECT_GT(e.actual_decrease, 1e-3 * std::abs(e.objective + e.actual_decrease));
  }
  EXPECT_NEAR(summary.final_objective, 0.25, 1e-3);
}

// A convexification that is NOT an inner approximation: it linearises the convex constraint
// |x| <= 1 to its tangent half-plane, so candidates can be truly infeasible. The engine must reject
// those, shrink the trust region, and accept only truly feasible, non-increasing iterates.
class OuterLinearisedDisk : public Convexification {
 public:
  int num_variables() const override { return 2; }
  double Objective(const VectorXd& x) override { return c.dot(x); }
  double Violation(const VectorXd& x) override { return std::max(0.0, x.norm() - 1.0); }
  Status Convexify(const VectorXd& x_k, conic::Problem* p) override {
    p->SetObjective(c);
    // |x| <= 1 linearised at x_k: |x_k| + (x_k/|x_k|)'(x - x_k) <= 1.
    const VectorXd n = x_k / x_k.norm();
    p->AddLinear("tangent", n.transpose(), VectorXd::Constant(1, 1.0 - x_k.norm() + n.dot(x_k)));
    return Status::Ok();
  }
  Eigen::Vector2d c{1.0, 2.0};
};

TEST(Ccp, TrustRegionRejectsInfeasibleStepsAndKeepsTheObjectiveMonotone) {
  OuterLinearisedDisk disk;
  Options options;
  options.initial_trust_radius = 1.0;
  options.max_iterations = 200;
  options.relative_tolerance = 1e-6;
  VectorXd x = Eigen::Vector2d(0.1, 0.2);
  Summary summary;
  Solve(options, disk, &x, &summary);
  EXPECT_TRUE(summary.feasible) << summary.FullReport();
  int rejected = 0;
  double previous = summary.initial_objective;
  for (const IterationLog& e : summary.log) {
    if (!e.accepted) {
      ++rejected;
      EXPECT_TRUE(e.violation > options.feasibility_tolerance || e.objective > previous);
      continue;
    }
    EXPECT_LE(e.violation, options.feasibility_tolerance);
    EXPECT_LE(e.objective, previous);
    previous = e.objective;
  }
  EXPECT_GT(rejected, 0) << summary.FullReport();
  EXPECT_LE(x.norm(), 1.0 + options.feasibility_tolerance);
  // The optimum of c'x on the unit disk is -|c|; the engine creeps towards it from inside (every
  // candidate of the outer model lies outside the disk, so progress is by short steps only).
  EXPECT_LT(summary.final_objective, -0.9 * disk.c.norm()) << summary.FullReport();
  EXPECT_GE(summary.final_objective, -disk.c.norm() - 1e-6);
}

// The crescent with its concave constraint spread over a grid: |x| >= rho_k for K points, with
// rho_k = 1 - 0.5 ((k - k*) / K)^2 <= 1, equal to 1 only at k*. The feasible set, and so the
// optimum (sqrt(15)/4, 1/4), is the crescent's; each convex subproblem is screened.
class GridCrescent : public Crescent {
 public:
  static constexpr int kPoints = 20000, kPeak = 7400;
  GridCrescent() : rho_(kPoints) {
    for (int k = 0; k < kPoints; ++k) rho_[k] = 1 - 0.5 * std::pow(double(k - kPeak) / kPoints, 2);
  }
  int grid_size() const override { return kPoints; }
  Status ConvexifyOnPoints(const VectorXd& x_k, std::span<const int> points,
                           conic::Problem* p) override {
    p->SetObjective(Eigen::Vector2d(0, 1));
    const Eigen::RowVector2d n = (x_k / x_k.norm()).transpose();
    MatrixXd G(points.size(), 2);
    VectorXd h(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      G.row(i) = -n;  // -(x_k/|x_k|)'x <= -rho_k
      h[i] = -rho_[points[i]];
    }
    p->AddLinear("outside circles", std::move(G), std::move(h));
    AddCone(p, "disk", cd(0, -0.5), Eigen::Vector2cd(1, I), 1.0, VectorXd::Zero(2));
    return Status::Ok();
  }
  void SubproblemViolation(const VectorXd& x_k, const VectorXd& x,
                           Eigen::Ref<VectorXd> violation) override {
    violation = (rho_.array() - (x_k / x_k.norm()).dot(x)).max(0.0).matrix();
  }

 private:
  VectorXd rho_;
};

TEST(Ccp, ScreenedSubproblemsGiveTheUnscreenedAnswer) {
  GridCrescent grid;
  Options options;
  options.relative_tolerance = 1e-10;
  options.initial_trust_radius = 10.0;
  VectorXd x_screened = Eigen::Vector2d(0.3, 1.3);
  Summary screened;
  Solve(options, grid, &x_screened, &screened);
  ASSERT_EQ(screened.termination, Termination::kConverged) << screened.FullReport();
  EXPECT_NEAR(x_screened[0], std::sqrt(15.0) / 4, 1e-6);
  EXPECT_NEAR(x_screened[1], 0.25, 1e-6);
  for (const IterationLog& e : screened.log) {
    EXPECT_GT(e.screening_rounds, 0);
    EXPECT_LT(e.working_set_size, GridCrescent::kPoints / 10);
  }
  // Without screening the engine calls Convexify, which for this class is the crescent itself
  // (the one binding circle): the same optimum.
  options.use_screening = false;
  VectorXd x_plain = Eigen::Vector2d(0.3, 1.3);
  Summary plain;
  Solve(options, grid, &x_plain, &plain);
  ASSERT_EQ(plain.termination, Termination::kConverged) << plain.FullReport();
  EXPECT_LT((x_plain - x_screened).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_EQ(plain.log.front().working_set_size, 0);
}

TEST(Ccp, RejectsBadInput) {
  Crescent crescent;
  VectorXd x = Eigen::Vector3d(0, 0, 0);
  Summary summary;
  Solve(Options(), crescent, &x, &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidInput);
  EXPECT_EQ(summary.message, "x: has 3 entries, expected 2");
  Options options;
  options.shrink_factor = 1.5;
  x = Eigen::Vector2d(0.3, 1.3);
  Solve(options, crescent, &x, &summary);
  EXPECT_EQ(summary.message, "options.shrink_factor: 1.5 is not in (0, 1)");
}

// Bisection on a parametric feasibility problem: there is x with |x| <= 1 and
// x1 + x2 >= alpha / 1000 iff alpha <= 1000 sqrt(2); each trial is a conic feasibility solve.
TEST(Bisection, FindsTheThresholdWithinTheToleranceRatio) {
  const double threshold = 1000 * std::sqrt(2.0);
  VectorXd last_feasible;
  int warm_start_mismatches = 0;
  FeasibilityTest test = [&](double alpha, const VectorXd& warm) -> StatusOr<FeasibilityResult> {
    if (last_feasible.size() && !warm.isApprox(last_feasible)) ++warm_start_mismatches;
    conic::Problem p(2);
    p.AddLinear("x1 + x2 >= alpha / 1000", Eigen::RowVector2d(-1, -1),
                VectorXd::Constant(1, -alpha / 1000));
    AddCone(&p, "disk", 0.0, Eigen::Vector2cd(1, I), 1.0, VectorXd::Zero(2));
    conic::Solution solution;
    conic::Summary summary;
    conic::Solve(conic::Options(), p, &solution, &summary);
    FeasibilityResult r;
    if (summary.termination == conic::Termination::kConverged) {
      r.feasible = true;
      r.x = solution.x;
      last_feasible = solution.x;
    } else if (summary.termination != conic::Termination::kInfeasible) {
      return Status(StatusCode::kFailed, summary.BriefReport());
    }
    r.note = conic::TerminationName(summary.termination);
    return r;
  };
  BisectionOptions options;
  options.alpha_min = 1.0;
  options.alpha_max = 1e5;
  BisectionSummary summary;
  ASSERT_TRUE(Bisect(options, test, Eigen::Vector2d(0, 0), &summary).ok());
  ASSERT_TRUE(summary.feasible) << summary.FullReport();
  EXPECT_TRUE(summary.converged);
  EXPECT_LE(summary.alpha, threshold * (1 + 1e-7));
  EXPECT_GT(summary.alpha_infeasible, threshold * (1 - 1e-7));
  EXPECT_LE(summary.alpha_infeasible / summary.alpha, 1.01);
  EXPECT_EQ(warm_start_mismatches, 0);
  // log2(log(1e5) / log(1.01)) ~ 10 geometric halvings, plus the two end points.
  EXPECT_LE(summary.steps.size(), 14u) << summary.FullReport();
  EXPECT_EQ(summary.steps[0].alpha, 1.0);
  EXPECT_EQ(summary.steps[1].alpha, 1e5);
  // The point is the one found at alpha (feasible there).
  EXPECT_GE(summary.x[0] + summary.x[1], summary.alpha / 1000 - 1e-7);
  EXPECT_LE(summary.x.norm(), 1 + 1e-7);

  // Feasible everywhere: done after alpha_max; nowhere: infeasible at alpha_min.
  options.alpha_max = 1000;
  ASSERT_TRUE(Bisect(options, test, Eigen::Vector2d(0, 0), &summary).ok());
  EXPECT_EQ(summary.alpha, 1000);
  EXPECT_EQ(summary.steps.size(), 2u);
  options.alpha_min = 2000;
  options.alpha_max = 4000;
  ASSERT_TRUE(Bisect(options, test, Eigen::Vector2d(0, 0), &summary).ok());
  EXPECT_FALSE(summary.feasible);
  EXPECT_EQ(summary.steps.size(), 1u);
}

TEST(Bisection, RejectsBadOptions) {
  BisectionOptions options;
  options.tolerance = 1.0;
  BisectionSummary summary;
  const Status s = Bisect(
      options,
      [](double, const VectorXd&) -> StatusOr<FeasibilityResult> { return FeasibilityResult{}; },
      VectorXd(), &summary);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.field(), "tolerance");
}

// Minimax FIR approximation over a dense frequency grid: minimise t s.t.
//   |sum_j h_j e^{-i j w_k} - d(w_k)| <= t  for every w_k in [0, pi],  d(w) = 1 / (1 - 0.6
//   e^{-iw}),
// variables (h_0..h_5, t). Its active points are a handful (equioscillation), the rest slack.
class MinimaxFir : public GridProblem {
 public:
  static constexpr int kTaps = 6;
  explicit MinimaxFir(int K) : a_(K), A_(K, kTaps + 1) {
    for (int k = 0; k < K; ++k) {
      const double w = std::numbers::pi * k / (K - 1);
      a_[k] = -1.0 / (1.0 - 0.6 * std::exp(-I * w));
      for (const auto& [w_p, r_p] :
           {std::pair(0.5, 4e-5), std::pair(1.3, 6e-5), std::pair(2.2, 3e-5)}) {
        a_[k] -= r_p / (1.0 - 0.9995 * std::exp(-I * (w - w_p)));
      }
      for (int j = 0; j < kTaps; ++j) A_(k, j) = std::exp(-I * double(j) * w);
      A_(k, kTaps) = 0.0;
    }
  }
  int num_variables() const override { return kTaps + 1; }
  int grid_size() const override { return static_cast<int>(a_.size()); }
  Status Build(std::span<const int> points, conic::Problem* p) override {
    ++builds;
    VectorXd c = VectorXd::Zero(kTaps + 1);
    c[kTaps] = 1;
    p->SetObjective(c);
    const int m = static_cast<int>(points.size());
    VectorXcd a(m);
    MatrixXcd A(m, kTaps + 1);
    for (int i = 0; i < m; ++i) {
      a[i] = a_[points[i]];
      A.row(i) = A_.row(points[i]);
    }
    MatrixXd g = MatrixXd::Zero(m, kTaps + 1);
    g.col(kTaps).setOnes();
    p->AddCones("fit", std::move(a), std::move(A), VectorXd::Zero(m), std::move(g));
    return Status::Ok();
  }
  void Violation(const VectorXd& x, Eigen::Ref<VectorXd> violation) override {
    violation = ((a_ + A_ * x.cast<cd>()).cwiseAbs().array() - x[kTaps]).max(0.0).matrix();
  }
  int builds = 0;

 private:
  VectorXcd a_;
  MatrixXcd A_;
};

TEST(Screening, ReturnsTheFullGridSolutionWithAFractionOfThePoints) {
  constexpr int K = 200000;
  MinimaxFir fir(K);
  ScreeningOptions options;
  // Tight, as the minimax optimum x moves ~1e3 times the objective's error. 1e-10 is as tight as
  // the native solver goes on this problem: at 1e-11 a 4182-point round ends numerical_failure.
  options.violation_tolerance = 1e-10;
  options.solver.feasibility_tolerance = options.solver.gap_tolerance = 1e-10;
  conic::Solution screened;
  ScreeningSummary summary;
  SolveScreened(options, fir, &screened, &summary);
  ASSERT_TRUE(summary.converged) << summary.FullReport();
  std::cout << summary.FullReport();
  EXPECT_LT(summary.working_set.size(), K / 20u) << summary.FullReport();
  EXPECT_GE(summary.rounds.size(), 2u) << summary.FullReport();
  for (size_t i = 1; i < summary.rounds.size(); ++i) {
    EXPECT_GT(summary.rounds[i].working_set_size, summary.rounds[i - 1].working_set_size);
  }
  EXPECT_EQ(summary.rounds.back().violated_points, 0);

  // The same problem on every point.
  std::vector<int> all(K);
  std::iota(all.begin(), all.end(), 0);
  conic::Problem full(fir.num_variables());
  ASSERT_TRUE(fir.Build(all, &full).ok());
  conic::Solution reference;
  conic::Summary reference_summary;
  conic::Solve(options.solver, full, &reference, &reference_summary);
  ASSERT_EQ(reference_summary.termination, conic::Termination::kConverged)
      << reference_summary.FullReport();
  EXPECT_NEAR(screened.objective, reference.objective, 1e-6 * std::abs(reference.objective));
  EXPECT_LT((screened.x - reference.x).lpNorm<Eigen::Infinity>(), 1e-6)
      << screened.x.transpose() << "\n"
      << reference.x.transpose();
  EXPECT_LE(full.MaxViolation(screened.x), options.violation_tolerance);
}

TEST(Screening, ReportsAnInfeasibleWorkingSet) {
  // t <= -1 with |fit| <= t: infeasible on any working set.
  class Infeasible : public MinimaxFir {
   public:
    Infeasible() : MinimaxFir(1000) {}
    Status Build(std::span<const int> points, conic::Problem* p) override {
      MinimaxFir::Build(points, p);
      VectorXd row = VectorXd::Zero(kTaps + 1);
      row[kTaps] = 1;
      p->AddLinear("t <= -1", row.transpose(), VectorXd::Constant(1, -1));
      return Status::Ok();
    }
  } infeasible;
  conic::Solution solution;
  ScreeningSummary summary;
  SolveScreened(ScreeningOptions(), infeasible, &solution, &summary);
  EXPECT_FALSE(summary.converged);
  EXPECT_NE(summary.message.find("infeasible"), std::string::npos) << summary.message;
}

}  // namespace
}  // namespace servotune::ccp
