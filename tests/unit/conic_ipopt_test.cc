// The Ipopt backend of conic::Solve on second-order cone programs with closed-form solutions, on
// random feasible problems (checked by a dual certificate computed here and against the native
// backend), and on infeasible, unbounded and malformed problems.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include "../../plugins/sdk/src/conic/ipopt_backend.h"  // internal: the backend called directly
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic {
namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr cd I(0.0, 1.0);

Options IpoptOptions() {
  Options options;
  options.backend = Backend::kIpopt;
  options.max_iterations = 500;
  return options;
}

// One cone |a + A x| <= b + g'x.
void AddCone(Problem* p, const std::string& name, cd a, const VectorXcd& A, double b,
             const VectorXd& g) {
  p->AddCones(name, VectorXcd::Constant(1, a), A.transpose(), VectorXd::Constant(1, b),
              g.transpose());
}

// The dual certificate, checked independently of the backend: z_lin >= 0, z_j in Q^3,
// c + G'z_lin - sum_j (z_t g_j + Re(A_j)' z_re + Im(A_j)' z_im) = 0, and the duality gap
// c'x - (-h'z_lin - sum_j <(b_j, Re a_j, Im a_j), z_j>) ~ 0 at a feasible x: then x is optimal.
void ExpectOptimalityCertificate(const Problem& p, const Solution& s, double tol) {
  ASSERT_EQ(s.z_linear.size(), p.num_linear());
  ASSERT_EQ(s.z_cones.rows(), p.num_cones());
  VectorXd residual = p.objective();
  double dual = 0.0;
  int row = 0;
  for (const LinearBlock& block : p.linear_blocks()) {
    const VectorXd z = s.z_linear.segment(row, block.size());
    EXPECT_GE(block.size() ? z.minCoeff() : 0.0, -tol) << block.name;
    residual += block.G.transpose() * z;
    dual -= block.h.dot(z);
    row += block.size();
  }
  row = 0;
  double scale = 1.0;
  for (const ConeBlock& block : p.cone_blocks()) {
    const MatrixXd z = s.z_cones.middleRows(row, block.size());
    for (int j = 0; j < block.size(); ++j) {
      EXPECT_GE(z(j, 0) - std::hypot(z(j, 1), z(j, 2)), -tol * (1 + z(j, 0)))
          << block.name << " cone " << j;
    }
    residual -= block.g.transpose() * z.col(0) + block.A.real().transpose() * z.col(1) +
                block.A.imag().transpose() * z.col(2);
    dual -= block.b.dot(z.col(0)) + block.a.real().dot(z.col(1)) + block.a.imag().dot(z.col(2));
    scale = std::max(scale, z.cwiseAbs().maxCoeff());
    row += block.size();
  }
  EXPECT_LT(residual.lpNorm<Eigen::Infinity>(), tol * scale);
  EXPECT_LT(p.MaxViolation(s.x), tol);
  EXPECT_NEAR(p.objective().dot(s.x), dual, tol * (1 + std::abs(dual)));
}

TEST(ConicIpopt, ProjectsAPointOntoTheSecondOrderCone) {
  // Project p = (p_t, p_re, p_im) onto Q^3 = {(t, r, i) : |r + i i| <= t}. With |p_ri| > |p_t| the
  // projection is ((p_t + |p_ri|) / 2) (1, p_ri / |p_ri|) at distance |(|p_ri| - p_t)| / sqrt(2).
  // Variables (t, r, i, w, s); the 3-norm |p - x| <= s as two nested modulus cones:
  //   |(p_t - t) + i (p_re - r)| <= w,  |w + i (p_im - i)| <= s.  minimise s.
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(1, 2, 1), Eigen::Vector3d(-0.5, 3, -4), Eigen::Vector3d(0.2, 0.3, -0.1)}) {
    Problem problem(5);
    VectorXd c = VectorXd::Zero(5);
    c[4] = 1;
    problem.SetObjective(c);
    VectorXcd A(5);
    VectorXd g = VectorXd::Zero(5);
    A << 0, 1, I, 0, 0;
    g[0] = 1;
    AddCone(&problem, "set", 0.0, A, 0.0, g);  // |r + i i| <= t
    A << -1, -I, 0, 0, 0;
    g.setZero();
    g[3] = 1;
    AddCone(&problem, "distance_1", cd(p[0], p[1]), A, 0.0, g);
    A << 0, 0, -I, 1, 0;
    g.setZero();
    g[4] = 1;
    AddCone(&problem, "distance_2", cd(0, p[2]), A, 0.0, g);

    Solution solution;
    Summary summary;
    Solve(IpoptOptions(), problem, &solution, &summary);
    ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
    const double radius = std::hypot(p[1], p[2]);
    Eigen::Vector3d expected = p;
    double distance = 0.0;
    if (radius > std::abs(p[0])) {
      expected = (p[0] + radius) / 2 * Eigen::Vector3d(1, p[1] / radius, p[2] / radius);
      distance = (radius - p[0]) / std::sqrt(2.0);
    }
    EXPECT_NEAR(solution.x[0], expected[0], 1e-6) << p.transpose();
    EXPECT_NEAR(solution.x[1], expected[1], 1e-6) << p.transpose();
    EXPECT_NEAR(solution.x[2], expected[2], 1e-6) << p.transpose();
    EXPECT_NEAR(summary.objective, distance, 1e-7) << p.transpose();
    EXPECT_NEAR(solution.objective, summary.objective, 1e-15);
    ExpectOptimalityCertificate(problem, solution, 1e-6);
  }
}

TEST(ConicIpopt, FindsTheMinimumNormSolutionOfLinearEquations) {
  // minimise |x|_2 s.t. M x = d, x in R^4: x* = M' (M M')^-1 d. The 4-norm as
  // |x1 + i x2| <= w1, |x3 + i x4| <= w2, |w1 + i w2| <= s; M x = d as two rows each.
  MatrixXd M(2, 4);
  M << 1, 2, -1, 0.5, 0, 1, 3, -2;
  const Eigen::Vector2d d(1, -2);
  const VectorXd expected = M.transpose() * (M * M.transpose()).ldlt().solve(d);

  Problem problem(7);  // x1..x4, w1, w2, s
  VectorXd c = VectorXd::Zero(7);
  c[6] = 1;
  problem.SetObjective(c);
  MatrixXd G = MatrixXd::Zero(4, 7);
  G.topLeftCorner(2, 4) = M;
  G.bottomLeftCorner(2, 4) = -M;
  VectorXd h(4);
  h << d, -d;
  problem.AddLinear("equations", G, h);
  VectorXcd A = VectorXcd::Zero(7);
  VectorXd g = VectorXd::Zero(7);
  A[0] = 1, A[1] = I, g[4] = 1;
  AddCone(&problem, "w1", 0.0, A, 0.0, g);
  A.setZero(), g.setZero();
  A[2] = 1, A[3] = I, g[5] = 1;
  AddCone(&problem, "w2", 0.0, A, 0.0, g);
  A.setZero(), g.setZero();
  A[4] = 1, A[5] = I, g[6] = 1;
  AddCone(&problem, "s", 0.0, A, 0.0, g);

  Solution solution;
  Summary summary;
  Solve(IpoptOptions(), problem, &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(solution.x[i], expected[i], 1e-6) << i;
  EXPECT_NEAR(summary.objective, expected.norm(), 1e-7);
  ExpectOptimalityCertificate(problem, solution, 1e-6);
}

TEST(ConicIpopt, SolvesADiskConstrainedLp) {
  // minimise c'x s.t. |x - x0| <= r: x* = x0 - r c / |c|, value c'x0 - r |c|.
  const Eigen::Vector2d c(3, -4), x0(0.5, 2);
  const double r = 1.5;
  Problem problem(2);
  problem.SetObjective(c);
  AddCone(&problem, "disk", cd(-x0[0], -x0[1]), Eigen::Vector2cd(1, I), r, VectorXd::Zero(2));
  Solution solution;
  Summary summary;
  Solve(IpoptOptions(), problem, &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  const Eigen::Vector2d expected = x0 - r * c / c.norm();
  EXPECT_NEAR(solution.x[0], expected[0], 1e-6);
  EXPECT_NEAR(solution.x[1], expected[1], 1e-6);
  EXPECT_NEAR(summary.objective, c.dot(x0) - r * c.norm(), 1e-7);
  ExpectOptimalityCertificate(problem, solution, 1e-6);
  // The cone multiplier has norm |c| and points along -c (stationarity c - Re(A)'z_re - ... = 0).
  EXPECT_NEAR(solution.z_cones(0, 0), c.norm(), 1e-6);
  EXPECT_NEAR(solution.z_cones(0, 1), c[0], 1e-6);
  EXPECT_NEAR(solution.z_cones(0, 2), c[1], 1e-6);
}

TEST(ConicIpopt, SolvesADiskCutByALinearRow) {
  // minimise -x2 s.t. |x| <= 1, x1 >= 0.6: both active at (0.6, 0.8), value -0.8. KKT: the row's
  // multiplier is 0.75 (from (0, -1) = -mu (0.6, 0.8) + z (-1, 0)... solved: mu = 1.25, z = 0.75).
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(0, -1));
  problem.AddLinear("x1_min", Eigen::RowVector2d(-1, 0), VectorXd::Constant(1, -0.6));
  AddCone(&problem, "disk", 0.0, Eigen::Vector2cd(1, I), 1.0, VectorXd::Zero(2));
  Solution solution;
  Summary summary;
  Solve(IpoptOptions(), problem, &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  EXPECT_NEAR(solution.x[0], 0.6, 1e-7);
  EXPECT_NEAR(solution.x[1], 0.8, 1e-7);
  EXPECT_NEAR(solution.z_linear[0], 0.75, 1e-6);
  EXPECT_NEAR(solution.z_cones(0, 0), 1.25, 1e-6);
  ExpectOptimalityCertificate(problem, solution, 1e-6);
}

// A random problem that is feasible (x_feasible strictly inside every cone) and bounded (a box).
Problem RandomFeasibleProblem(int n, int m, unsigned seed, bool with_g) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.1, 1.0);
  VectorXd x_feasible(n);
  for (int i = 0; i < n; ++i) x_feasible[i] = normal(rng);
  Problem p(n);
  VectorXd c(n);
  for (int i = 0; i < n; ++i) c[i] = normal(rng);
  p.SetObjective(c);
  VectorXcd a(m);
  MatrixXcd A(m, n);
  MatrixXd g = MatrixXd::Zero(m, n);
  for (int j = 0; j < m; ++j) {
    a[j] = cd(normal(rng), normal(rng));
    for (int i = 0; i < n; ++i) A(j, i) = cd(normal(rng), normal(rng)) / std::sqrt(double(n));
    if (with_g) {
      for (int i = 0; i < n; ++i) g(j, i) = 0.3 * normal(rng) / std::sqrt(double(n));
    }
  }
  // b = |a + A x_f| - g'x_f + slack: x_f satisfies every cone with margin slack > 0.
  VectorXd b(m);
  const VectorXcd u = a + A * x_feasible.cast<cd>();
  for (int j = 0; j < m; ++j) b[j] = std::abs(u[j]) - g.row(j).dot(x_feasible) + uniform(rng);
  p.AddCones("random", a, A, b, g);
  p.AddBounds(x_feasible.array() - 3.0, x_feasible.array() + 3.0);
  return p;
}

struct RandomCase {
  int n, m;
  unsigned seed;
  bool with_g;
};

class ConicIpoptRandom : public ::testing::TestWithParam<RandomCase> {};

TEST_P(ConicIpoptRandom, IsCertifiedOptimalAndAgreesWithTheNativeBackend) {
  const RandomCase rc = GetParam();
  const Problem problem = RandomFeasibleProblem(rc.n, rc.m, rc.seed, rc.with_g);
  Solution ipopt, native;
  Summary ipopt_summary, native_summary;
  Solve(IpoptOptions(), problem, &ipopt, &ipopt_summary);
  ASSERT_EQ(ipopt_summary.termination, Termination::kConverged) << ipopt_summary.FullReport();
  ExpectOptimalityCertificate(problem, ipopt, 1e-6);

  Options native_options;
  native_options.backend = Backend::kNative;
  Solve(native_options, problem, &native, &native_summary);
  ASSERT_EQ(native_summary.termination, Termination::kConverged) << native_summary.FullReport();
  EXPECT_NEAR(ipopt_summary.objective, native_summary.objective,
              1e-6 * std::max(1.0, std::abs(native_summary.objective)));
}

INSTANTIATE_TEST_SUITE_P(
    Sizes, ConicIpoptRandom,
    ::testing::Values(RandomCase{1, 1, 1, false}, RandomCase{1, 20, 2, true},
                      RandomCase{2, 1, 3, true}, RandomCase{2, 100, 4, false},
                      RandomCase{3, 1000, 5, true},
                      RandomCase{5, 10, 6, true} /* optimum on a cone's apex */,
                      RandomCase{12, 300, 7, true}, RandomCase{33, 300, 8, true},
                      RandomCase{60, 60, 9, true}, RandomCase{60, 200, 10, false},
                      RandomCase{2, 30000, 11, true}, RandomCase{8, 10000, 12, true},
                      RandomCase{1, 100000, 13, true}),
    [](const ::testing::TestParamInfo<RandomCase>& info) {
      char name[64];  // snprintf: GCC 12 warns falsely (-Wrestrict) on "n" + std::string
      std::snprintf(name, sizeof name, "n%d_m%d%s", info.param.n, info.param.m,
                    info.param.with_g ? "_g" : "");
      return std::string(name);
    });

TEST(ConicIpopt, DetectsAnInfeasibleProblem) {
  // |x1 + i x2| <= 1 and x1 >= 2.
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(1, 1));
  problem.AddLinear("x1_min", Eigen::RowVector2d(-1, 0), VectorXd::Constant(1, -2));
  AddCone(&problem, "disk", 0.0, Eigen::Vector2cd(1, I), 1.0, VectorXd::Zero(2));
  Solution solution;
  Summary summary;
  Solve(IpoptOptions(), problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInfeasible) << summary.FullReport();
  EXPECT_FALSE(summary.IsSolutionUsable());
}

TEST(ConicIpopt, DetectsAConeThatNoPointSatisfies) {
  Problem problem(1);
  problem.SetObjective(VectorXd::Ones(1));
  AddCone(&problem, "negative", 0.0, VectorXcd::Ones(1), -1.0, VectorXd::Zero(1));
  Solution solution;
  Summary summary;
  internal::SolveWithIpopt(IpoptOptions(), problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInfeasible);
  EXPECT_EQ(summary.message, "cone block 'negative' cone 0: |a + A x| <= b = -1 < 0 for every x");
}

TEST(ConicIpopt, ReportsAnUnboundedProblem) {
  // minimise -x1 s.t. |x2| <= 1: x1 is free.
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(-1, 0));
  AddCone(&problem, "x2", 0.0, Eigen::Vector2cd(0, 1), 1.0, VectorXd::Zero(2));
  Solution solution;
  Summary summary;
  internal::SolveWithIpopt(IpoptOptions(), problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kUnbounded) << summary.FullReport();
}

TEST(ConicIpopt, RejectsNonFiniteDataNamingTheBlock) {
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(1, 0));
  Eigen::Vector2cd A(1, I);
  A[1] = cd(std::nan(""), 0);
  AddCone(&problem, "circle", 0.0, A, 1.0, VectorXd::Zero(2));
  Solution solution;
  Summary summary;
  internal::SolveWithIpopt(IpoptOptions(), problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidProblem);
  EXPECT_EQ(summary.message, "cone block 'circle': A(0, 1) is not finite");
}

TEST(ConicIpopt, KeepsTheIterationLogAndStopsAtTheIterationLimit) {
  const Problem problem = RandomFeasibleProblem(4, 50, 21, true);
  Options options = IpoptOptions();
  options.log_iterations = true;
  Solution solution;
  Summary summary;
  Solve(options, problem, &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  EXPECT_NE(summary.full_log.find("inf_pr"), std::string::npos);
  EXPECT_EQ(summary.backend, Backend::kIpopt);
  EXPECT_EQ(summary.num_cones, 50);
  EXPECT_LT(summary.gap, 1e-6);
  EXPECT_LT(summary.dual_residual, 1e-6);

  options.max_iterations = 2;
  Solve(options, problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kIterationLimit);
  EXPECT_EQ(summary.iterations, 2);
}

TEST(ConicIpopt, StopsAtTheTimeLimitAndSaysSo) {
  // Converges in tens of iterations without a limit (ConicIpoptRandom n8_m10000_g); a microsecond
  // is less than one.
  const Problem problem = RandomFeasibleProblem(8, 10000, 12, true);
  Options options = IpoptOptions();
  options.time_limit_s = 1e-6;
  Solution solution;
  Summary summary;
  Solve(options, problem, &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kTimeLimit) << summary.FullReport();
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_STREQ(TerminationName(summary.termination), "time_limit");
}

}  // namespace
}  // namespace servotune::conic
