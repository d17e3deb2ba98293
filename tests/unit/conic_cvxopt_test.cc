// The native conic backend against CVXOPT's conelp on the saved problems of tests/data/conic
// (generated and solved by tests/data/conic/make_problems.py with /usr/bin/python3): the same
// classification and, when optimal, the same objective to 1e-6 relative.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../data/conic/problem_file.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic {
namespace {

constexpr int kNumProblems = 20;

std::string ProblemPath(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "problem_%02d.txt", index);
  return std::string(SERVOTUNE_SOURCE_DIR) + "/tests/data/conic/" + name;
}

Termination ExpectedTermination(const std::string& cvxopt_status) {
  if (cvxopt_status == "primal_infeasible") return Termination::kInfeasible;
  if (cvxopt_status == "dual_infeasible") return Termination::kUnbounded;
  return Termination::kConverged;
}

class AgainstCvxopt : public ::testing::TestWithParam<int> {};

TEST_P(AgainstCvxopt, SameStatusAndObjective) {
  std::string error;
  const auto file = testing::ReadProblemFile(ProblemPath(GetParam()), &error);
  ASSERT_TRUE(file.has_value()) << error;
  ASSERT_TRUE(file->reference.has_value()) << "no cvxopt line in " << ProblemPath(GetParam());
  const testing::CvxoptReference& reference = *file->reference;
  ASSERT_NE(reference.status, "unknown") << "conelp did not solve this problem";

  Options options;
  Solution solution;
  Summary summary;
  Solve(options, file->problem, &solution, &summary);
  ASSERT_EQ(summary.termination, ExpectedTermination(reference.status)) << summary.FullReport();
  if (summary.termination == Termination::kConverged) {
    EXPECT_NEAR(solution.objective, reference.objective,
                1e-6 * std::max(1.0, std::abs(reference.objective)))
        << summary.BriefReport() << " vs conelp " << reference.objective;
  }
}

INSTANTIATE_TEST_SUITE_P(SavedProblems, AgainstCvxopt, ::testing::Range(0, kNumProblems),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return "problem_" + std::to_string(info.param);
                         });

}  // namespace
}  // namespace servotune::conic
