// ga::Solve and ga::NelderMead on functions with known minima: the sphere, Rastrigin (many local
// minima, the global one at 0), Rosenbrock's valley, a bound-constrained minimum; determinism per
// seed; bad options.
#include "servotune/sdk/ga/ga.h"

#include <gtest/gtest.h>

#include <cmath>

#include "servotune/sdk/ga/nelder_mead.h"

namespace servotune::ga {
namespace {

double Sphere(const Eigen::VectorXd& x) { return (x.array() - 0.3).square().sum(); }

// f = 10 n + sum x_j^2 - 10 cos(2 pi x_j): global minimum 0 at x = 0, local minima near every
// integer point with f ~ sum x_j^2 >= 1.
double Rastrigin(const Eigen::VectorXd& x) {
  return 10.0 * x.size() + (x.array().square() - 10.0 * (2.0 * EIGEN_PI * x.array()).cos()).sum();
}

double Rosenbrock(const Eigen::VectorXd& x) {
  return 100.0 * std::pow(x(1) - x(0) * x(0), 2) + std::pow(1.0 - x(0), 2);
}

TEST(Ga, SphereMinimumIsFoundWithinTheGaResolution) {
  Options options;
  options.generations = 60;
  Summary summary;
  Solve(options, Sphere, Eigen::VectorXd::Constant(5, -2.0), Eigen::VectorXd::Constant(5, 2.0),
        &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_LT(summary.cost, 1e-3);
  EXPECT_LT((summary.x.array() - 0.3).abs().maxCoeff(), 0.03);
  EXPECT_EQ(summary.evaluations, 100 + 59 * (100 - options.elite_count));
  EXPECT_EQ(summary.generations, 60);
  // Elitism: the best cost never gets worse.
  for (size_t g = 1; g < summary.best_cost_history.size(); ++g) {
    EXPECT_LE(summary.best_cost_history[g], summary.best_cost_history[g - 1]);
  }
}

TEST(Ga, RastriginGlobalBasinIsFoundAndNelderMeadRefinesIt) {
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    Options options;
    options.seed = seed;
    options.generations = 40;
    Summary summary;
    Solve(options, Rastrigin, Eigen::Vector2d(-5.12, -5.12), Eigen::Vector2d(5.12, 5.12), &summary);
    ASSERT_TRUE(summary.IsSolutionUsable());
    // Every other local minimum costs about 1 or more.
    EXPECT_LT(summary.cost, 0.5) << "seed " << seed;
    NelderMeadOptions nm;
    nm.initial_step = 0.05;
    NelderMeadSummary refined;
    NelderMead(nm, Rastrigin, summary.x, {}, {}, &refined);
    ASSERT_TRUE(refined.IsSolutionUsable()) << refined.message;
    EXPECT_EQ(refined.termination, NelderMeadTermination::kConverged);
    EXPECT_LT(refined.cost, 1e-12) << "seed " << seed;
    EXPECT_LT(refined.x.norm(), 1e-7) << "seed " << seed;
  }
}

TEST(Ga, SameSeedSameResultOtherSeedOtherPath) {
  Options options;
  options.seed = 42;
  Summary a, b, c;
  const Eigen::Vector3d lo(-5, -5, -5), hi(5, 5, 5);
  Solve(options, Rastrigin, lo, hi, &a);
  Solve(options, Rastrigin, lo, hi, &b);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.best_cost_history, b.best_cost_history);
  EXPECT_EQ(a.seed, 42u);
  options.seed = 43;
  Solve(options, Rastrigin, lo, hi, &c);
  EXPECT_NE(a.x, c.x);
}

TEST(Ga, RandomGeneratorMomentsAndRange) {
  Random random(7);
  double sum = 0.0, sum2 = 0.0, usum = 0.0;
  const int n = 200000;
  int counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const double z = random.Normal();
    sum += z;
    sum2 += z * z;
    const double u = random.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    usum += u;
    ++counts[random.UniformInt(5)];
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  for (int c : counts) EXPECT_NEAR(c, n / 5.0, 0.02 * n / 5.0);
}

TEST(Ga, NelderMeadFollowsRosenbrocksValley) {
  NelderMeadOptions options;
  options.max_evaluations = 5000;
  options.initial_step = 0.1;
  NelderMeadSummary summary;
  NelderMead(options, Rosenbrock, Eigen::Vector2d(-1.2, 1.0), {}, {}, &summary);
  ASSERT_EQ(summary.termination, NelderMeadTermination::kConverged) << summary.FullReport();
  EXPECT_NEAR(summary.x(0), 1.0, 1e-6);
  EXPECT_NEAR(summary.x(1), 1.0, 1e-6);
}

TEST(Ga, NelderMeadStaysInTheBox) {
  // min (x - 2)^2 + (y + 3)^2 over [0, 1] x [-1, 1]: the corner (1, -1).
  auto f = [](const Eigen::VectorXd& x) { return std::pow(x(0) - 2, 2) + std::pow(x(1) + 3, 2); };
  NelderMeadSummary summary;
  NelderMead(NelderMeadOptions{}, f, Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(0, -1),
             Eigen::Vector2d(1, 1), &summary);
  ASSERT_TRUE(summary.IsSolutionUsable());
  EXPECT_NEAR(summary.x(0), 1.0, 1e-8);
  EXPECT_NEAR(summary.x(1), -1.0, 1e-8);
}

TEST(Ga, InvalidOptionsAndBoundsAreNamed) {
  Summary summary;
  Options options;
  options.population = 1;
  Solve(options, Sphere, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(summary.message.find("population"), std::string::npos) << summary.message;
  Solve(Options{}, Sphere, Eigen::Vector2d(0, 2), Eigen::Vector2d(1, 1), &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(summary.message.find("bounds[1]"), std::string::npos) << summary.message;
  options = Options{};
  options.elite_count = 100;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("elite_count"), std::string::npos);
  NelderMeadOptions nm;
  nm.initial_step = 0.0;
  NelderMeadSummary nm_summary;
  NelderMead(nm, Sphere, Eigen::Vector2d(0, 0), {}, {}, &nm_summary);
  EXPECT_EQ(nm_summary.termination, NelderMeadTermination::kInvalidProblem);
  EXPECT_NE(nm_summary.message.find("initial_step"), std::string::npos);
}

TEST(Ga, ReportsSayHowItEnded) {
  Summary summary;
  Solve(Options{}, Sphere, Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), &summary);
  EXPECT_NE(summary.BriefReport().find("completed"), std::string::npos);
  EXPECT_NE(summary.FullReport().find("seed          1"), std::string::npos)
      << summary.FullReport();
}

}  // namespace
}  // namespace servotune::ga
