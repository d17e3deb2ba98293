// The native conic backend: analytic SOCPs (exact to 1e-8), random feasible problems checked for
// KKT optimality from the problem data (not from the solver's own residuals), and random infeasible
// / unbounded problems whose certificates the test verifies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "../data/conic/random_problems.h"
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic {
namespace {

using testing::HDot;
using testing::RandomData;
using testing::RandomFeasibleProblem;
using testing::RandomShape;
using testing::TransposeTimes;

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;
constexpr cd kI(0.0, 1.0);
// Quantities that the objective determines only to second order (a point on the surface of a cone
// when the objective is a distance) are fixed only to about sqrt(gap) = 1e-4 by the tolerances
// below.
constexpr double kSqrtGapTolerance = 1e-4;

struct Solved {
  Solution solution;
  Summary summary;
};

// The tests use the default tolerances (1e-9 relative residuals and gap).
Options TestOptions() { return Options(); }

Solved SolveNative(const Problem& problem, Options options = TestOptions()) {
  options.backend = Backend::kNative;
  options.log_iterations = options.log_iterations || std::getenv("CONIC_LOG") != nullptr;
  Solved out;
  Solve(options, problem, &out.solution, &out.summary);
  return out;
}

// e_i' as a 1 x n real row.
MatrixXd UnitRow(int n, int i) {
  MatrixXd row = MatrixXd::Zero(1, n);
  row(0, i) = 1.0;
  return row;
}

// ---------------------------------------------------------------------------------------------------
// Analytic problems.

// Projection of p = (p0, p1) = (1, 3 + 4i) onto Q^3 = {(t, u): |u| <= t}. Variables
// x = (y0, Re y1, Im y1, r, t): minimise t s.t. y in Q^3, |y1 - p1| <= r, |(y0 - p0) + i r| <= t,
// so t = |y - p|. With |p1| = 5 > |p0| the projection is ((p0 + |p1|) / 2) (1, p1 / |p1|) = (3, 1.8
// + 2.4i) at distance (|p1| - p0) / sqrt(2) = 2 sqrt(2).
TEST(ConicNative, ProjectionOfAPointOntoTheCone) {
  const int n = 5;
  Problem problem(n);
  problem.SetObjective(UnitRow(n, 4).transpose());
  MatrixXcd A(1, n);
  A << 0, 1, kI, 0, 0;
  problem.AddCones("y in Q3", VectorXcd::Zero(1), A, VectorXd::Zero(1), UnitRow(n, 0));
  problem.AddCones("|y1 - p1| <= r", VectorXcd::Constant(1, -cd(3, 4)), A, VectorXd::Zero(1),
                   UnitRow(n, 3));
  MatrixXcd B(1, n);
  B << 1, 0, 0, kI, 0;
  problem.AddCones("|(y0 - p0) + i r| <= t", VectorXcd::Constant(1, -1.0), B, VectorXd::Zero(1),
                   UnitRow(n, 4));
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  EXPECT_NEAR(r.solution.objective, 2.0 * std::sqrt(2.0), 1e-8);
  // The distance is flat to second order along the cone's surface, so a gap eps fixes the point
  // only to about sqrt(2 t eps).
  EXPECT_NEAR(r.solution.x[0], 3.0, kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.x[1], 1.8, kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.x[2], 2.4, kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.x[3], 2.0, kSqrtGapTolerance);
}

// Minimum-norm point of the half-plane a'x >= beta, a = (3, 4), beta = 10: x = beta a / |a|^2 =
// (1.2, 1.6), |x| = 2. Variables (x1, x2, t): minimise t s.t. |x1 + i x2| <= t, -a'x <= -beta.
TEST(ConicNative, MinimumNormPointOfAHalfPlane) {
  Problem problem(3);
  problem.SetObjective(Eigen::Vector3d(0, 0, 1));
  MatrixXcd A(1, 3);
  A << 1, kI, 0;
  problem.AddCones("norm", VectorXcd::Zero(1), A, VectorXd::Zero(1), UnitRow(3, 2));
  MatrixXd G(1, 3);
  G << -3, -4, 0;
  problem.AddLinear("a'x >= 10", G, VectorXd::Constant(1, -10.0));
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  EXPECT_NEAR(r.solution.objective, 2.0, 1e-8);
  EXPECT_NEAR(r.solution.x[0], 1.2, 1e-8);
  EXPECT_NEAR(r.solution.x[1], 1.6, 1e-8);
  // Multiplier of the linear row: stationarity gives z = |x| / beta ... = 1 / |a| = 0.2.
  EXPECT_NEAR(r.solution.z_linear[0], 0.2, 1e-8);
}

// The smallest disk holding 1, -1 and i: the hypotenuse of a right triangle is its diameter, so the
// centre is 0 and the radius 1. Variables (cx, cy, t): minimise t s.t. |p_k - (cx + i cy)| <= t.
TEST(ConicNative, MinimumNormMinimaxCentre) {
  Problem problem(3);
  problem.SetObjective(Eigen::Vector3d(0, 0, 1));
  VectorXcd p(3);
  p << 1.0, -1.0, kI;
  MatrixXcd A(3, 3);
  A.col(0).setConstant(-1.0);
  A.col(1).setConstant(-kI);
  A.col(2).setZero();
  MatrixXd g = MatrixXd::Zero(3, 3);
  g.col(2).setOnes();
  problem.AddCones("|p_k - c| <= t", p, A, VectorXd::Zero(3), g);
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  EXPECT_NEAR(r.solution.objective, 1.0, 1e-8);
  // Moving the centre along the y axis changes the radius only to second order (sqrt(1 + d^2)).
  EXPECT_NEAR(r.solution.x[0], 0.0, kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.x[1], 0.0, kSqrtGapTolerance);
}

// Linear objective over a disk: minimise c'x s.t. |x - x0| <= rho gives x = x0 - rho c / |c|,
// objective c'x0 - rho |c|.
TEST(ConicNative, DiskConstrainedLp) {
  const Eigen::Vector2d c(1.0, 2.0), x0(3.0, -1.0);
  const double rho = 2.0;
  Problem problem(2);
  problem.SetObjective(c);
  MatrixXcd A(1, 2);
  A << 1, kI;
  problem.AddCones("disk", VectorXcd::Constant(1, -cd(x0[0], x0[1])), A, VectorXd::Constant(1, rho),
                   MatrixXd::Zero(1, 2));
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  const Eigen::Vector2d expected = x0 - rho * c / c.norm();
  EXPECT_NEAR(r.solution.objective, c.dot(x0) - rho * c.norm(), 1e-8);
  EXPECT_NEAR(r.solution.x[0], expected[0], 1e-8);
  EXPECT_NEAR(r.solution.x[1], expected[1], 1e-8);
}

// Linear rows and a cone both active: minimise -x1 - x2 s.t. |x| <= 1, x1 <= 1/2, x2 <= 2
// (inactive). The disk optimum (1, 1)/sqrt(2) violates x1 <= 1/2, so x = (1/2, sqrt(3)/2).
TEST(ConicNative, LinearRowsAndConesTogether) {
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(-1.0, -1.0));
  MatrixXcd A(1, 2);
  A << 1, kI;
  problem.AddCones("unit disk", VectorXcd::Zero(1), A, VectorXd::Ones(1), MatrixXd::Zero(1, 2));
  problem.AddBounds(Eigen::Vector2d::Constant(-std::numeric_limits<double>::infinity()),
                    Eigen::Vector2d(0.5, 2.0));
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  EXPECT_NEAR(r.solution.x[0], 0.5, 1e-8);
  EXPECT_NEAR(r.solution.x[1], std::sqrt(3.0) / 2.0, 1e-8);
  EXPECT_NEAR(r.solution.objective, -0.5 - std::sqrt(3.0) / 2.0, 1e-8);
  // Multipliers: the inactive bound has z = 0; stationarity c + G'z = 0 gives the cone multiplier
  // z_t = |x| ... = 1 / x2 * 1 = 2 / sqrt(3) and the bound's 1 - x1 / x2 = 1 - 1 / sqrt(3).
  // (The multipliers, like a point on a cone's surface, are fixed to about sqrt(gap).)
  EXPECT_NEAR(r.solution.z_linear[0], 1.0 - 1.0 / std::sqrt(3.0), kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.z_linear[1], 0.0, kSqrtGapTolerance);
  EXPECT_NEAR(r.solution.z_cones(0, 0), 2.0 / std::sqrt(3.0), kSqrtGapTolerance);
}

// ---------------------------------------------------------------------------------------------------
// Random problems. Everything below is checked from the problem data: slacks, multipliers and
// certificates are recomputed here, never taken from the solver's residuals.

// max over cones of |(re, im)| - t (<= 0 inside Q^3), and over linear multipliers of -y.
double DistanceOutsideDualCone(const VectorXd& y_linear, const MatrixXd& y_cones) {
  double worst = -std::numeric_limits<double>::infinity();
  if (y_linear.size() > 0) worst = std::max(worst, -y_linear.minCoeff());
  if (y_cones.rows() > 0) {
    const Eigen::ArrayXd norm =
        (y_cones.col(1).array().square() + y_cones.col(2).array().square()).sqrt();
    worst = std::max(worst, (norm - y_cones.col(0).array()).maxCoeff());
  }
  return worst;
}

// The KKT conditions at (x, z) from the data: primal feasibility, z in K*, stationarity
// c + G'z = 0 and complementarity s'z = 0, all relative to the size of the terms involved.
void ExpectKktOptimal(const Problem& problem, const Solution& solution, double tolerance) {
  const VectorXd& x = solution.x;
  const double scale_x = std::max(1.0, x.lpNorm<Eigen::Infinity>());
  EXPECT_LE(problem.MaxViolation(x), tolerance * scale_x) << "primal feasibility";
  const double scale_z =
      std::max({1.0, solution.z_linear.size() ? solution.z_linear.lpNorm<Eigen::Infinity>() : 0.0,
                solution.z_cones.size() ? solution.z_cones.lpNorm<Eigen::Infinity>() : 0.0});
  EXPECT_LE(DistanceOutsideDualCone(solution.z_linear, solution.z_cones), tolerance * scale_z)
      << "z in K*";
  const VectorXd& c = problem.objective();
  const VectorXd stationarity = c + TransposeTimes(problem, solution.z_linear, solution.z_cones);
  EXPECT_LE(stationarity.lpNorm<Eigen::Infinity>(),
            tolerance * std::max(1.0, c.lpNorm<Eigen::Infinity>()))
      << "stationarity c + G'z = 0";
  // Complementarity: s'z = c'x + h'z (primal minus dual objective) with s = h - G x from the data.
  double sz = 0.0;
  int row = 0;
  for (const LinearBlock& block : problem.linear_blocks()) {
    sz += (block.h - block.G * x).dot(solution.z_linear.segment(row, block.size()));
    row += block.size();
  }
  int cone = 0;
  const VectorXcd xc = x.cast<cd>();
  for (const ConeBlock& block : problem.cone_blocks()) {
    const int m = block.size();
    const VectorXcd u = block.a + block.A * xc;
    sz += (block.b + block.g * x).dot(solution.z_cones.col(0).segment(cone, m));
    sz += u.real().dot(solution.z_cones.col(1).segment(cone, m));
    sz += u.imag().dot(solution.z_cones.col(2).segment(cone, m));
    cone += m;
  }
  EXPECT_LE(std::abs(sz), tolerance * std::max(1.0, std::abs(c.dot(x)))) << "complementarity";
  EXPECT_NEAR(solution.objective, c.dot(x), 1e-12 * std::max(1.0, std::abs(c.dot(x))));
}

class RandomFeasible : public ::testing::TestWithParam<RandomShape> {};

TEST_P(RandomFeasible, SatisfiesTheKktConditions) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed);
  const Problem problem = RandomFeasibleProblem(shape, &random);
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  ExpectKktOptimal(problem, r.solution, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, RandomFeasible,
    ::testing::Values(RandomShape{1, 1, 0, false, 1}, RandomShape{1, 5, 2, true, 2},
                      RandomShape{2, 3, 0, false, 3}, RandomShape{2, 50, 4, true, 4},
                      RandomShape{3, 10, 3, true, 5}, RandomShape{5, 100, 0, false, 6},
                      RandomShape{10, 1000, 10, true, 7}, RandomShape{20, 5000, 0, true, 8},
                      RandomShape{33, 20000, 33, false, 9}, RandomShape{60, 20000, 0, true, 10},
                      RandomShape{4, 100000, 2, false, 11}, RandomShape{60, 200, 60, true, 12}),
    [](const ::testing::TestParamInfo<RandomShape>& info) {
      return "n" + std::to_string(info.param.n) + "_cones" + std::to_string(info.param.cones) +
             "_linear" + std::to_string(info.param.linear) + (info.param.with_g ? "_g" : "");
    });

// Infeasible: data such that y in K with G'y = 0 and h'y = -1 exists (then no x can satisfy
// h - G x in K, since y'(h - G x) = h'y < 0 would contradict y'(h - Gx) >= 0).
Problem RandomInfeasibleProblem(const RandomShape& shape, RandomData* random) {
  RandomShape feasible = shape;
  Problem base = RandomFeasibleProblem(feasible, random);
  // Rebuild with a cone 0 whose g and b absorb G'y and h'y.
  const int n = shape.n, m = shape.cones;
  VectorXd y_linear(shape.linear);
  for (int i = 0; i < shape.linear; ++i) y_linear[i] = random->Uniform(0.0, 1.0);
  MatrixXd y_cones(m, 3);
  for (int j = 0; j < m; ++j) {
    y_cones(j, 1) = random->Normal();
    y_cones(j, 2) = random->Normal();
    y_cones(j, 0) = std::hypot(y_cones(j, 1), y_cones(j, 2)) + random->Uniform(0.0, 1.0);
  }
  y_cones(0, 0) += 1.0;
  const VectorXd gty = TransposeTimes(base, y_linear, y_cones);
  const double hy = HDot(base, y_linear, y_cones);
  Problem problem(n);
  problem.SetObjective(base.objective());
  for (size_t k = 0; k < base.cone_blocks().size(); ++k) {
    ConeBlock block = base.cone_blocks()[k];
    if (k == 0) {
      // G'y gains -y_t0 dg_0 and h'y gains y_t0 db_0.
      block.g.row(0) += gty.transpose() / y_cones(0, 0);
      block.b[0] -= (hy + 1.0) / y_cones(0, 0);
    }
    problem.AddCones(block.name, block.a, block.A, block.b, block.g);
  }
  for (const LinearBlock& block : base.linear_blocks())
    problem.AddLinear(block.name, block.G, block.h);
  return problem;
}

// Unbounded: a feasible problem with a direction d, -G d in K and c'd = -1.
Problem RandomUnboundedProblem(const RandomShape& shape, RandomData* random) {
  Problem base = RandomFeasibleProblem(shape, random);
  const int n = shape.n;
  const VectorXd d = random->Vector(n);
  Problem problem(n);
  const VectorXcd dc = d.cast<cd>();
  for (const ConeBlock& original : base.cone_blocks()) {
    ConeBlock block = original;
    // Make g_j'd >= |A_j d| (+ margin) by moving g_j along d; b keeps x0 feasible (it grows).
    const Eigen::ArrayXd ad = (block.A * dc).array().abs();
    for (int j = 0; j < block.size(); ++j) {
      const double need = ad[j] + 0.1 - block.g.row(j).dot(d);
      if (need > 0.0) block.g.row(j) += need * d.transpose() / d.squaredNorm();
    }
    // Keep the problem feasible: x = 0 strictly feasible.
    const Eigen::ArrayXd a_modulus = block.a.array().abs();
    block.b = (a_modulus + 1.0).matrix();
    problem.AddCones(block.name, block.a, block.A, block.b, block.g);
  }
  for (const LinearBlock& original : base.linear_blocks()) {
    LinearBlock block = original;
    for (int i = 0; i < block.size(); ++i) {  // G_i d <= -0.1
      const double excess = block.G.row(i).dot(d) + 0.1;
      if (excess > 0.0) block.G.row(i) -= excess * d.transpose() / d.squaredNorm();
    }
    block.h = VectorXd::Ones(block.size());
    problem.AddLinear(block.name, block.G, block.h);
  }
  VectorXd c = random->Vector(n);
  c -= (c.dot(d) + 1.0) * d / d.squaredNorm();  // c'd = -1
  problem.SetObjective(c);
  return problem;
}

class RandomInfeasible : public ::testing::TestWithParam<RandomShape> {};

// y = (z_linear, z_cones) is a Farkas certificate of the whole problem: y in K*, h'y = -1, G'y = 0.
void ExpectFarkasCertificate(const Problem& problem, const Solved& r) {
  ASSERT_EQ(r.summary.termination, Termination::kInfeasible) << r.summary.FullReport();
  ASSERT_EQ(r.solution.z_cones.rows(), problem.num_cones());
  const VectorXd& yl = r.solution.z_linear;
  const MatrixXd& yc = r.solution.z_cones;
  const double scale =
      std::max({1.0, yl.size() ? yl.lpNorm<Eigen::Infinity>() : 0.0, yc.lpNorm<Eigen::Infinity>()});
  EXPECT_LE(DistanceOutsideDualCone(yl, yc), 1e-9 * scale) << "y in K*";
  EXPECT_NEAR(HDot(problem, yl, yc), -1.0, 1e-9);
  // |G'y| relative to the size of the sum (the certificate is approximate to
  // feasibility_tolerance).
  double terms = 0.0;
  for (const ConeBlock& block : problem.cone_blocks()) {
    terms = std::max(terms, block.A.cwiseAbs().maxCoeff());
  }
  EXPECT_LE(TransposeTimes(problem, yl, yc).lpNorm<Eigen::Infinity>(), 1e-7 * scale * terms)
      << "G'y = 0";
}

TEST_P(RandomInfeasible, IsClassifiedWithAFarkasCertificate) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed);
  const Problem problem = RandomInfeasibleProblem(shape, &random);
  ExpectFarkasCertificate(problem, SolveNative(problem));
}

class RandomUnbounded : public ::testing::TestWithParam<RandomShape> {};

// certificate_x = d is an unbounded direction: c'd = -1, G d <= 0, |A_j d| <= g_j'd.
void ExpectUnboundedDirection(const Problem& problem, const Solved& r) {
  ASSERT_EQ(r.summary.termination, Termination::kUnbounded) << r.summary.FullReport();
  const VectorXd& d = r.solution.certificate_x;
  ASSERT_EQ(d.size(), problem.num_variables());
  EXPECT_NEAR(problem.objective().dot(d), -1.0, 1e-9) << "c'd = -1";
  const double tolerance = 1e-7 * std::max(1.0, d.lpNorm<Eigen::Infinity>());
  for (const LinearBlock& block : problem.linear_blocks()) {
    if (block.size() > 0) {
      EXPECT_LE((block.G * d).maxCoeff(), tolerance) << "G d <= 0";
    }
  }
  const VectorXcd dc = d.cast<cd>();
  for (const ConeBlock& block : problem.cone_blocks()) {
    const Eigen::ArrayXd excess = (block.A * dc).array().abs() - (block.g * d).array();
    EXPECT_LE(excess.maxCoeff(), tolerance) << "|A d| <= g'd";
  }
}

TEST_P(RandomUnbounded, IsClassifiedWithAnUnboundedDirection) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed);
  const Problem problem = RandomUnboundedProblem(shape, &random);
  ExpectUnboundedDirection(problem, SolveNative(problem));
}

const auto kCertificateShapes = ::testing::Values(
    RandomShape{1, 3, 0, true, 21}, RandomShape{2, 5, 2, true, 22}, RandomShape{5, 50, 5, true, 23},
    RandomShape{20, 1000, 0, true, 24}, RandomShape{40, 20000, 10, true, 25});
const auto kShapeName = [](const ::testing::TestParamInfo<RandomShape>& info) {
  return "n" + std::to_string(info.param.n) + "_cones" + std::to_string(info.param.cones) +
         "_linear" + std::to_string(info.param.linear);
};
INSTANTIATE_TEST_SUITE_P(Shapes, RandomInfeasible, kCertificateShapes, kShapeName);
INSTANTIATE_TEST_SUITE_P(Shapes, RandomUnbounded, kCertificateShapes, kShapeName);

// Options::working_set: the relaxation on a working set of cones must give the whole problem's
// optimum (KKT on all cones, the same objective as the direct solve), certify infeasibility for
// the whole problem, and fall back to all cones when the relaxation is unbounded.
Options WorkingSetOptions() {
  Options options = TestOptions();
  options.working_set = true;
  return options;
}

class WorkingSet : public ::testing::TestWithParam<RandomShape> {};

TEST_P(WorkingSet, GivesTheOptimumOfAllCones) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed);
  const Problem problem = RandomFeasibleProblem(shape, &random);
  const Solved direct = SolveNative(problem);
  const Solved with_set = SolveNative(problem, WorkingSetOptions());
  ASSERT_EQ(with_set.summary.termination, Termination::kConverged) << with_set.summary.FullReport();
  EXPECT_GE(with_set.summary.working_set_rounds, 1);
  EXPECT_LT(with_set.summary.working_set_cones, shape.cones);
  ASSERT_EQ(with_set.solution.z_cones.rows(), shape.cones);
  ExpectKktOptimal(problem, with_set.solution, 1e-6);
  EXPECT_NEAR(with_set.summary.objective, direct.summary.objective,
              1e-7 * std::max(1.0, std::abs(direct.summary.objective)));
}

TEST_P(WorkingSet, CertifiesInfeasibilityForAllCones) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed + 100);
  const Problem problem = RandomInfeasibleProblem(shape, &random);
  ExpectFarkasCertificate(problem, SolveNative(problem, WorkingSetOptions()));
}

TEST_P(WorkingSet, FallsBackToAllConesWhenTheRelaxationIsUnbounded) {
  const RandomShape& shape = GetParam();
  RandomData random(shape.seed + 200);
  const Problem problem = RandomUnboundedProblem(shape, &random);
  ExpectUnboundedDirection(problem, SolveNative(problem, WorkingSetOptions()));
}

INSTANTIATE_TEST_SUITE_P(Shapes, WorkingSet,
                         ::testing::Values(RandomShape{1, 3000, 0, true, 31},
                                           RandomShape{2, 3000, 0, true, 32},
                                           RandomShape{2, 100000, 2, false, 33},
                                           RandomShape{8, 20000, 4, true, 34},
                                           RandomShape{33, 10000, 0, true, 35}),
                         kShapeName);

// ---------------------------------------------------------------------------------------------------
// The sparse (CHOLMOD) normal equations give the same answer as the dense ones.

TEST(ConicNative, CholmodPathMatchesDensePath) {
  // 40 variables, 600 cones each touching 3 variables: G is ~7% dense.
  const int n = 40, m = 600;
  RandomData random(77);
  const VectorXd x0 = random.Vector(n);
  MatrixXcd A = MatrixXcd::Zero(m, n);
  MatrixXd g = MatrixXd::Zero(m, n);
  std::mt19937 pick(5);
  for (int j = 0; j < m; ++j) {
    for (int k = 0; k < 3; ++k) {
      const int i = static_cast<int>(pick() % n);
      A(j, i) = cd(random.Normal(), random.Normal());
      if (k == 0) g(j, i) = 0.3 * random.Normal();
    }
  }
  const VectorXcd a = random.ComplexMatrix(m, 1);
  const Eigen::ArrayXd modulus = (a + A * x0.cast<cd>()).array().abs();
  VectorXd b(m);
  for (int j = 0; j < m; ++j) b[j] = modulus[j] - g.row(j).dot(x0) + random.Uniform(0.1, 2.0);
  Problem problem(n);
  problem.AddCones("sparse", a, A, b, g);
  problem.AddBounds(x0.array() - 3.0,
                    x0.array() + 3.0);  // every variable bounded: the optimum exists
  VectorXd z_linear = VectorXd::Zero(problem.num_linear());
  MatrixXd z_cones(m, 3);
  for (int j = 0; j < m; ++j) {
    z_cones(j, 1) = random.Normal();
    z_cones(j, 2) = random.Normal();
    z_cones(j, 0) = std::hypot(z_cones(j, 1), z_cones(j, 2)) + random.Uniform(0.1, 1.0);
  }
  problem.SetObjective(-TransposeTimes(problem, z_linear, z_cones) + random.Vector(n));

  Options dense;
  Options sparse;
  sparse.dense_schur_max_variables = 10;  // n = 40 > 10 and G is sparse: CHOLMOD
  const Solved d = SolveNative(problem, dense);
  const Solved c = SolveNative(problem, sparse);
  ASSERT_EQ(d.summary.termination, Termination::kConverged) << d.summary.FullReport();
  ASSERT_EQ(c.summary.termination, Termination::kConverged) << c.summary.FullReport();
  EXPECT_EQ(d.summary.linear_solver, "dense LLT");
  EXPECT_EQ(c.summary.linear_solver, "CHOLMOD");
  EXPECT_NEAR(c.solution.objective, d.solution.objective,
              1e-8 * std::max(1.0, std::abs(d.solution.objective)));
  ExpectKktOptimal(problem, c.solution, 1e-6);
}

// ---------------------------------------------------------------------------------------------------
// Free variables, invalid input, options.

TEST(ConicNative, VariableInNoConstraintWithCostIsUnbounded) {
  Problem problem(3);
  problem.SetObjective(Eigen::Vector3d(0.0, 0.0, 2.0));
  MatrixXcd A(1, 3);
  A << 1, kI, 0;
  problem.AddCones("disk", VectorXcd::Zero(1), A, VectorXd::Ones(1), MatrixXd());
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kUnbounded) << r.summary.FullReport();
  EXPECT_NEAR(problem.objective().dot(r.solution.certificate_x), -1.0, 1e-12);
  EXPECT_NEAR(r.solution.certificate_x.head(2).norm(), 0.0, 1e-12);
}

TEST(ConicNative, VariableInNoConstraintWithoutCostIsHarmless) {
  // x2 appears nowhere and costs nothing: the regularised normal equations keep it at 0.
  Problem problem(3);
  problem.SetObjective(Eigen::Vector3d(1.0, 2.0, 0.0));
  MatrixXcd A(1, 3);
  A << 1, kI, 0;
  problem.AddCones("disk", VectorXcd::Zero(1), A, VectorXd::Ones(1), MatrixXd());
  const Solved r = SolveNative(problem);
  ASSERT_EQ(r.summary.termination, Termination::kConverged) << r.summary.FullReport();
  EXPECT_NEAR(r.solution.objective, -std::sqrt(5.0), 1e-8);
  EXPECT_NEAR(r.solution.x[2], 0.0, 1e-8);
}

TEST(ConicNative, NonFiniteDataIsAnInvalidProblemNamingBlockAndIndex) {
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(1.0, 1.0));
  MatrixXcd A = MatrixXcd::Ones(3, 2);
  A(1, 0) = cd(std::numeric_limits<double>::quiet_NaN(), 0.0);
  problem.AddLinear("rows", MatrixXd::Identity(2, 2), VectorXd::Ones(2));
  problem.AddCones("performance", VectorXcd::Zero(3), A, VectorXd::Ones(3), MatrixXd());
  const Solved r = SolveNative(problem);
  EXPECT_EQ(r.summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(r.summary.message.find("cone block 0 'performance'"), std::string::npos)
      << r.summary.message;
  EXPECT_NE(r.summary.message.find("A(1, 0)"), std::string::npos) << r.summary.message;

  Problem infinite(2);
  infinite.AddLinear("rows", MatrixXd::Identity(2, 2),
                     Eigen::Vector2d(1.0, std::numeric_limits<double>::infinity()));
  const Solved s = SolveNative(infinite);
  EXPECT_EQ(s.summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(s.summary.message.find("h[1]"), std::string::npos) << s.summary.message;
}

TEST(ConicNative, SizeMismatchIsRejectedWhenTheBlockIsAdded) {
  Problem problem(2);
  EXPECT_THROW(problem.AddLinear("rows", MatrixXd::Ones(3, 2), VectorXd::Ones(2)),
               std::invalid_argument);
  EXPECT_THROW(problem.AddCones("cones", VectorXcd::Zero(2), MatrixXcd::Ones(2, 3),
                                VectorXd::Ones(2), MatrixXd()),
               std::invalid_argument);
  EXPECT_THROW(problem.SetObjective(VectorXd::Ones(3)), std::invalid_argument);
  try {
    problem.AddCones("performance", VectorXcd::Zero(2), MatrixXcd::Ones(2, 2), VectorXd::Ones(3),
                     MatrixXd());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cone block 'performance'"), std::string::npos)
        << e.what();
  }
}

TEST(ConicNative, InvalidOptionsAreReported) {
  Options options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error));
  options.feasibility_tolerance = -1.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("feasibility_tolerance"), std::string::npos) << error;
  Problem problem(1);
  problem.AddBounds(VectorXd::Zero(1), VectorXd::Ones(1));
  const Solved r = SolveNative(problem, options);
  EXPECT_EQ(r.summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(r.summary.message.find("feasibility_tolerance"), std::string::npos);
}

// Options::time_limit_s ends a solve as kTimeLimit (kept apart from the iteration limit, as
// Clarabel does): a 20000-cone problem cannot take an iteration in a microsecond, while without
// the limit it converges, and with an iteration limit instead it says that.
TEST(ConicNative, StopsAtTheTimeLimitAndSaysSo) {
  RandomData random(34);
  const Problem problem = RandomFeasibleProblem(RandomShape{8, 20000, 4, true, 34}, &random);
  ASSERT_EQ(SolveNative(problem).summary.termination, Termination::kConverged);

  Options limited;
  limited.time_limit_s = 1e-6;
  const Solved timed = SolveNative(problem, limited);
  EXPECT_EQ(timed.summary.termination, Termination::kTimeLimit) << timed.summary.FullReport();
  EXPECT_FALSE(timed.summary.IsSolutionUsable());
  EXPECT_NE(timed.summary.message.find("time limit of 1e-06 s"), std::string::npos)
      << timed.summary.message;
  EXPECT_NE(timed.summary.BriefReport().find("native: time_limit"), std::string::npos)
      << timed.summary.BriefReport();

  Options few_iterations;
  few_iterations.max_iterations = 1;
  EXPECT_EQ(SolveNative(problem, few_iterations).summary.termination, Termination::kIterationLimit);
}

TEST(ConicNative, SummaryReports) {
  Problem problem(2);
  problem.SetObjective(Eigen::Vector2d(1.0, 2.0));
  MatrixXcd A(1, 2);
  A << 1, kI;
  problem.AddCones("disk", VectorXcd::Zero(1), A, VectorXd::Ones(1), MatrixXd());
  Options options;
  options.log_iterations = true;
  const Solved r = SolveNative(problem, options);
  ASSERT_EQ(r.summary.termination, Termination::kConverged);
  EXPECT_GT(r.summary.iterations, 0);
  EXPECT_LE(r.summary.primal_residual, options.feasibility_tolerance);
  EXPECT_LE(r.summary.dual_residual, options.feasibility_tolerance);
  EXPECT_LE(r.summary.gap, options.gap_tolerance);
  EXPECT_NE(r.summary.full_log.find("pcost"), std::string::npos);
  // One log row per iteration plus the header and the final state.
  EXPECT_EQ(std::count(r.summary.full_log.begin(), r.summary.full_log.end(), '\n'),
            r.summary.iterations + 2);
  const std::string full = r.summary.FullReport();
  EXPECT_NE(full.find("converged"), std::string::npos);
  EXPECT_NE(full.find("Solve time"), std::string::npos);
  EXPECT_NE(r.summary.BriefReport().find("native: converged"), std::string::npos)
      << r.summary.BriefReport();
}

}  // namespace
}  // namespace servotune::conic
