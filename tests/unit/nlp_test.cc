// nlp::Solve (Ipopt) on problems with known optima: HS071 (Hock & Schittkowski problem 71, the
// example shipped with Ipopt), Rosenbrock's function under a bound (analytic optimum) and on the
// unit disk (checked through the KKT conditions computed here, independently of Ipopt's own test).
#include <gtest/gtest.h>

#include <cmath>

#include "servotune/sdk/nlp/solver.h"

namespace servotune::nlp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// HS071: minimise x1 x4 (x1 + x2 + x3) + x3 s.t. x1 x2 x3 x4 >= 25, sum x_i^2 = 40, 1 <= x <= 5.
// Optimum f* = 17.0140171451792 at x* = (1, 4.74299963, 3.82114998, 1.37940829) (Hock &
// Schittkowski 1981; Ipopt's documentation).
enum class Derivatives { kDense, kSparse, kLimitedMemory };

Problem Hs071(Derivatives derivatives) {
  Problem p;
  p.num_variables = 4;
  p.num_constraints = 2;
  p.variable_lower = Eigen::VectorXd::Constant(4, 1.0);
  p.variable_upper = Eigen::VectorXd::Constant(4, 5.0);
  p.constraint_lower = Eigen::Vector2d(25.0, 40.0);
  p.constraint_upper = Eigen::Vector2d(kInf, 40.0);
  p.objective = [](const Eigen::VectorXd& x, double* f) {
    *f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    return true;
  };
  p.gradient = [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> g) {
    g << x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1, x[0] * (x[0] + x[1] + x[2]);
    return true;
  };
  p.constraints = [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> c) {
    c << x.prod(), x.squaredNorm();
    return true;
  };
  auto jacobian = [](const Eigen::VectorXd& x) {
    Eigen::Matrix<double, 2, 4> j;
    j << x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2],
        2 * x.transpose();
    return j;
  };
  // sigma hess f + lambda_0 hess(prod x) + lambda_1 * 2 I.
  auto hessian = [](const Eigen::VectorXd& x, double sigma, const Eigen::VectorXd& lambda) {
    Eigen::Matrix4d h = Eigen::Matrix4d::Zero();
    h(0, 0) = sigma * 2 * x[3];
    h(1, 0) = sigma * x[3];
    h(2, 0) = sigma * x[3];
    h(3, 0) = sigma * (2 * x[0] + x[1] + x[2]);
    h(3, 1) = sigma * x[0];
    h(3, 2) = sigma * x[0];
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < i; ++j) {
        double others = 1.0;
        for (int k = 0; k < 4; ++k) {
          if (k != i && k != j) others *= x[k];
        }
        h(i, j) += lambda[0] * others;
      }
      h(i, i) += 2 * lambda[1];
    }
    return h;
  };
  switch (derivatives) {
    case Derivatives::kDense:
      p.dense_jacobian = [jacobian](const Eigen::VectorXd& x, Eigen::MatrixXd* j) {
        *j = jacobian(x);
        return true;
      };
      p.dense_hessian = [hessian](const Eigen::VectorXd& x, double sigma,
                                  const Eigen::VectorXd& lambda, Eigen::MatrixXd* h) {
        *h = hessian(x, sigma, lambda);  // lower triangle filled; the rest zero
        return true;
      };
      break;
    case Derivatives::kSparse:
    case Derivatives::kLimitedMemory:
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 4; ++c) p.jacobian_pattern.Add(r, c);
      }
      p.sparse_jacobian = [jacobian](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> v) {
        const Eigen::Matrix<double, 2, 4> j = jacobian(x);
        for (int e = 0; e < 8; ++e) v[e] = j(e / 4, e % 4);
        return true;
      };
      if (derivatives == Derivatives::kSparse) {
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c <= r; ++c) p.hessian_pattern.Add(r, c);
        }
        p.sparse_hessian = [hessian, pattern = p.hessian_pattern](
                               const Eigen::VectorXd& x, double sigma,
                               const Eigen::VectorXd& lambda, Eigen::Ref<Eigen::VectorXd> v) {
          const Eigen::Matrix4d h = hessian(x, sigma, lambda);
          for (int e = 0; e < pattern.size(); ++e) v[e] = h(pattern.rows[e], pattern.cols[e]);
          return true;
        };
      }
      break;
  }
  return p;
}

class Hs071Test : public ::testing::TestWithParam<Derivatives> {};

TEST_P(Hs071Test, ReachesTheKnownOptimum) {
  const Problem problem = Hs071(GetParam());
  Options options;
  options.tolerance = 1e-10;
  Solution solution;
  Summary summary;
  Solve(options, problem, Eigen::Vector4d(1, 5, 5, 1), &solution, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  // Our bound relaxation of 1e-9 * max(1, |bound|) lowers f by about 1.5e-8.
  EXPECT_NEAR(summary.objective, 17.0140172891, 3e-8);
  EXPECT_NEAR(solution.x[0], 1.0, 1e-6);
  EXPECT_NEAR(solution.x[1], 4.74299963, 1e-6);
  EXPECT_NEAR(solution.x[2], 3.82114998, 1e-6);
  EXPECT_NEAR(solution.x[3], 1.37940829, 1e-6);
  EXPECT_NEAR(solution.constraints[1], 40.0, 1e-7);
  // Ipopt relaxes bounds by 1e-9 * max(1, |bound|) at the default constraint_tolerance.
  EXPECT_GE(solution.constraints[0], 25.0 - 25 * 1e-9 - 1e-12);
  EXPECT_EQ(summary.exact_hessian, GetParam() != Derivatives::kLimitedMemory);
  // The product constraint is active at its lower bound: Ipopt's multiplier is <= 0 there.
  EXPECT_LT(solution.lambda[0], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Derivatives, Hs071Test,
                         ::testing::Values(Derivatives::kDense, Derivatives::kSparse,
                                           Derivatives::kLimitedMemory));

// Rosenbrock f = (1 - x)^2 + 100 (y - x^2)^2.
Problem Rosenbrock() {
  Problem p;
  p.num_variables = 2;
  p.objective = [](const Eigen::VectorXd& v, double* f) {
    *f = std::pow(1 - v[0], 2) + 100 * std::pow(v[1] - v[0] * v[0], 2);
    return true;
  };
  p.gradient = [](const Eigen::VectorXd& v, Eigen::Ref<Eigen::VectorXd> g) {
    g << -2 * (1 - v[0]) - 400 * v[0] * (v[1] - v[0] * v[0]), 200 * (v[1] - v[0] * v[0]);
    return true;
  };
  return p;
}

TEST(NlpRosenbrock, UnderABoundHasTheAnalyticOptimum) {
  // For x <= 1/2: f >= (1 - x)^2 >= 1/4, with equality at (1/2, 1/4).
  Problem p = Rosenbrock();
  p.variable_upper = Eigen::Vector2d(0.5, kInf);
  Solution solution;
  Summary summary;
  Solve(Options(), p, Eigen::Vector2d(-1.2, 1.0), &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  EXPECT_NEAR(solution.x[0], 0.5, 1e-7);
  EXPECT_NEAR(solution.x[1], 0.25, 1e-7);
  EXPECT_NEAR(summary.objective, 0.25, 1e-8);
  EXPECT_NEAR(solution.z_upper[0], 1.0, 1e-6);  // df/dx = -2 (1 - x) = -1 at the bound
  EXPECT_FALSE(summary.exact_hessian);
}

TEST(NlpRosenbrock, OnTheUnitDiskSatisfiesKkt) {
  // Minimise Rosenbrock s.t. x^2 + y^2 <= 1. The unconstrained optimum (1, 1) is outside, so the
  // disk is active: grad f + mu * 2 (x, y) = 0 with mu >= 0. Reference optimum from SciPy
  // (/usr/bin/python3, scipy.optimize.minimize SLSQP, ftol 1e-14): (0.786415153057,
  // 0.617698313939), f = 0.0456748087195.
  Problem p = Rosenbrock();
  p.num_constraints = 1;
  p.constraint_lower = Eigen::VectorXd::Constant(1, -kInf);
  p.constraint_upper = Eigen::VectorXd::Constant(1, 1.0);
  p.constraints = [](const Eigen::VectorXd& v, Eigen::Ref<Eigen::VectorXd> c) {
    c[0] = v.squaredNorm();
    return true;
  };
  p.dense_jacobian = [](const Eigen::VectorXd& v, Eigen::MatrixXd* j) {
    *j = 2 * v.transpose();
    return true;
  };
  p.dense_hessian = [](const Eigen::VectorXd& v, double sigma, const Eigen::VectorXd& lambda,
                       Eigen::MatrixXd* h) {
    (*h)(0, 0) = sigma * (2 - 400 * (v[1] - 3 * v[0] * v[0])) + 2 * lambda[0];
    (*h)(1, 0) = sigma * -400 * v[0];
    (*h)(1, 1) = sigma * 200 + 2 * lambda[0];
    return true;
  };
  Options options;
  options.tolerance = 1e-10;
  Solution solution;
  Summary summary;
  Solve(options, p, Eigen::Vector2d(0, 0), &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  const Eigen::Vector2d x = solution.x;
  EXPECT_NEAR(x.squaredNorm(), 1.0, 2e-9);  // bound relaxation 1e-9
  Eigen::VectorXd grad(2);
  p.gradient(solution.x, grad);
  const double mu = -grad.dot(x) / (2 * x.squaredNorm());  // least-squares multiplier
  EXPECT_GT(mu, 0.0);
  EXPECT_LT((grad + mu * 2 * x).norm(), 1e-7);
  EXPECT_NEAR(solution.lambda[0], mu, 1e-6);
  EXPECT_NEAR(x[0], 0.786415153057, 1e-8);
  EXPECT_NEAR(x[1], 0.617698313939, 1e-8);
  EXPECT_NEAR(summary.objective, 0.0456748087195, 1e-9);
}

TEST(NlpSolve, DetectsAnInfeasibleProblem) {
  // x^2 <= -1 has no solution.
  Problem p;
  p.num_variables = 1;
  p.num_constraints = 1;
  p.constraint_lower = Eigen::VectorXd::Constant(1, -kInf);
  p.constraint_upper = Eigen::VectorXd::Constant(1, -1.0);
  p.objective = [](const Eigen::VectorXd& x, double* f) {
    *f = x[0];
    return true;
  };
  p.gradient = [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) {
    g[0] = 1;
    return true;
  };
  p.constraints = [](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> c) {
    c[0] = x[0] * x[0];
    return true;
  };
  p.dense_jacobian = [](const Eigen::VectorXd& x, Eigen::MatrixXd* j) {
    (*j)(0, 0) = 2 * x[0];
    return true;
  };
  Solution solution;
  Summary summary;
  Solve(Options(), p, Eigen::VectorXd::Constant(1, 3.0), &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInfeasible) << summary.FullReport();
  EXPECT_FALSE(summary.IsSolutionUsable());
}

TEST(NlpSolve, RejectsBadInputNamingTheField) {
  Problem p = Rosenbrock();
  p.variable_lower = Eigen::Vector2d(0, 3);
  p.variable_upper = Eigen::Vector2d(1, 1);
  Solution solution;
  Summary summary;
  Solve(Options(), p, Eigen::Vector2d(0, 0), &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidProblem);
  EXPECT_EQ(summary.message, "problem.variable_lower[1]: 3 is greater than variable_upper[1] = 1");

  p = Rosenbrock();
  p.num_constraints = 1;
  p.constraint_lower = p.constraint_upper = Eigen::VectorXd::Zero(1);
  p.constraints = [](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd>) { return true; };
  Solve(Options(), p, Eigen::Vector2d(0, 0), &solution, &summary);
  EXPECT_EQ(summary.termination, Termination::kInvalidProblem);
  EXPECT_NE(summary.message.find("dense_jacobian"), std::string::npos) << summary.message;

  Solve(Options(), Rosenbrock(), Eigen::Vector3d(0, 0, 0), &solution, &summary);
  EXPECT_EQ(summary.message, "x0: has 3 entries, expected 2");

  Options options;
  options.tolerance = -1;
  Solve(options, Rosenbrock(), Eigen::Vector2d(0, 0), &solution, &summary);
  EXPECT_EQ(summary.message, "options.tolerance: -1 is not positive");
}

TEST(NlpSolve, ReportsAnObjectiveThatCannotBeEvaluated) {
  Problem p = Rosenbrock();
  p.objective = [](const Eigen::VectorXd&, double*) -> bool { throw std::runtime_error("boom"); };
  Solution solution;
  Summary summary;
  Solve(Options(), p, Eigen::Vector2d(0, 0), &solution, &summary);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_NE(summary.message.find("objective threw: boom"), std::string::npos) << summary.message;
}

TEST(NlpSolve, KeepsAnIterationLog) {
  Options options;
  options.log_iterations = true;
  Solution solution;
  Summary summary;
  Solve(options, Rosenbrock(), Eigen::Vector2d(-1.2, 1.0), &solution, &summary);
  ASSERT_EQ(summary.termination, Termination::kConverged) << summary.FullReport();
  EXPECT_NEAR(solution.x[0], 1.0, 1e-6);
  // One header line plus one line per iteration (iteration 0 included).
  EXPECT_EQ(std::count(summary.full_log.begin(), summary.full_log.end(), '\n'),
            summary.iterations + 2);
  EXPECT_NE(summary.FullReport().find("limited-memory BFGS"), std::string::npos);
}

}  // namespace
}  // namespace servotune::nlp
