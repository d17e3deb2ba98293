// conic::Solve (solver.h): checks the options and the data, then hands the problem to a backend.
#include "servotune/sdk/conic/solver.h"

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>

#include "conic/ipopt_backend.h"
#include "conic/native_ipm.h"
#include "conic/working_set.h"
#include "core/report_text.h"

namespace servotune::conic {
namespace {

using servotune::internal::Format;

// The first non-finite entry of a matrix, as "name(i, j) = nan" (or "name[i] = inf" for vectors).
template <typename Matrix>
std::optional<std::string> FirstNonFinite(const std::string& name, const Matrix& m) {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (std::isfinite(std::abs(m(i, j)))) continue;
      char index[64];
      if (m.cols() == 1) {
        std::snprintf(index, sizeof(index), "[%td]", static_cast<std::ptrdiff_t>(i));
      } else {
        std::snprintf(index, sizeof(index), "(%td, %td)", static_cast<std::ptrdiff_t>(i),
                      static_cast<std::ptrdiff_t>(j));
      }
      std::string what = name;
      what.append(index).append(" is not finite");
      return what;
    }
  }
  return std::nullopt;
}

std::string SizeMismatch(const std::string& field, Eigen::Index rows, Eigen::Index cols,
                         Eigen::Index expected_rows, Eigen::Index expected_cols) {
  return field + " is " + std::to_string(rows) + " x " + std::to_string(cols) + ", expected " +
         std::to_string(expected_rows) + " x " + std::to_string(expected_cols);
}

// Why the problem cannot be solved as given (sizes, NaN/Inf), or nullopt.
std::optional<std::string> ValidateProblem(const Problem& problem) {
  const int n = problem.num_variables();
  if (n < 1) return std::string("the problem has no variables");
  const Eigen::VectorXd& c = problem.objective();
  if (c.size() != n) return SizeMismatch("objective", c.size(), 1, n, 1);
  if (auto bad = FirstNonFinite("objective", c)) return bad;
  const auto& linear = problem.linear_blocks();
  for (size_t k = 0; k < linear.size(); ++k) {
    const LinearBlock& block = linear[k];
    const std::string prefix = "linear block " + std::to_string(k) + " '" + block.name + "': ";
    if (block.G.rows() != block.h.size() || block.G.cols() != n) {
      return prefix + SizeMismatch("G", block.G.rows(), block.G.cols(), block.h.size(), n);
    }
    if (auto bad = FirstNonFinite("G", block.G)) return prefix + *bad;
    if (auto bad = FirstNonFinite("h", block.h)) return prefix + *bad;
  }
  const auto& cones = problem.cone_blocks();
  for (size_t k = 0; k < cones.size(); ++k) {
    const ConeBlock& block = cones[k];
    const std::string prefix = "cone block " + std::to_string(k) + " '" + block.name + "': ";
    const Eigen::Index m = block.a.size();
    if (block.A.rows() != m || block.A.cols() != n) {
      return prefix + SizeMismatch("A", block.A.rows(), block.A.cols(), m, n);
    }
    if (block.b.size() != m) return prefix + SizeMismatch("b", block.b.size(), 1, m, 1);
    if (block.g.rows() != m || block.g.cols() != n) {
      return prefix + SizeMismatch("g", block.g.rows(), block.g.cols(), m, n);
    }
    if (auto bad = FirstNonFinite("a", block.a)) return prefix + *bad;
    if (auto bad = FirstNonFinite("A", block.A)) return prefix + *bad;
    if (auto bad = FirstNonFinite("b", block.b)) return prefix + *bad;
    if (auto bad = FirstNonFinite("g", block.g)) return prefix + *bad;
  }
  return std::nullopt;
}

}  // namespace

const char* BackendName(Backend b) {
  switch (b) {
    case Backend::kNative:
      return "native";
    case Backend::kIpopt:
      return "ipopt";
  }
  return "unknown";
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged:
      return "converged";
    case Termination::kInfeasible:
      return "infeasible";
    case Termination::kUnbounded:
      return "unbounded";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kTimeLimit:
      return "time_limit";
    case Termination::kNumericalFailure:
      return "numerical_failure";
    case Termination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

bool Options::IsValid(std::string* error) const {
  const auto fail = [error](std::string message) {
    if (error != nullptr) *error = std::move(message);
    return false;
  };
  if (backend != Backend::kNative && backend != Backend::kIpopt) {
    return fail("backend: unknown value " + std::to_string(static_cast<int>(backend)));
  }
  if (max_iterations < 0) {
    return fail("max_iterations: " + std::to_string(max_iterations) + " is negative");
  }
  if (!(feasibility_tolerance > 0.0 && feasibility_tolerance < 1.0)) {
    return fail("feasibility_tolerance: " + Format("%g", feasibility_tolerance) +
                " is not in (0, 1)");
  }
  if (!(gap_tolerance > 0.0 && gap_tolerance < 1.0)) {
    return fail("gap_tolerance: " + Format("%g", gap_tolerance) + " is not in (0, 1)");
  }
  if (dense_schur_max_variables < 0) {
    return fail("dense_schur_max_variables: " + std::to_string(dense_schur_max_variables) +
                " is negative");
  }
  if (working_set_initial_cones < 1 || working_set_cones_per_round < 1) {
    return fail("working_set_initial_cones, working_set_cones_per_round: " +
                std::to_string(working_set_initial_cones) + ", " +
                std::to_string(working_set_cones_per_round) + " must be positive");
  }
  if (!(time_limit_s >= 0.0 && std::isfinite(time_limit_s))) {
    return fail("time_limit_s: " + Format("%g", time_limit_s) +
                " is not a finite non-negative number");
  }
  return true;
}

std::string Summary::BriefReport() const {
  char line[256];
  std::snprintf(line, sizeof(line),
                "conic %s: %s, objective %.10g, %d iterations, %.3g s (n = %d, linear = %d, "
                "cones = %d)",
                BackendName(backend), TerminationName(termination), objective, iterations,
                setup_time_s + solve_time_s, num_variables, num_linear, num_cones);
  return line;
}

std::string Summary::FullReport() const {
  std::string report;
  char line[256];
  const auto row = [&](const char* label, const std::string& value) {
    std::snprintf(line, sizeof(line), "%-24s %s\n", label, value.c_str());
    report += line;
  };
  report += "Conic solver report\n-------------------\n";
  row("Backend", BackendName(backend));
  row("Variables", std::to_string(num_variables));
  row("Linear rows", std::to_string(num_linear));
  row("Cones (Q^3)", std::to_string(num_cones));
  if (!linear_solver.empty()) row("Linear solver", linear_solver);
  if (working_set_rounds > 0) {
    row("Working set",
        Format("%d of %d cones, %d solves", working_set_cones, num_cones, working_set_rounds));
  }
  report += "\n";
  if (!full_log.empty()) report += full_log + "\n";
  row("Termination", TerminationName(termination));
  row("Message", message);
  row("Iterations", std::to_string(iterations));
  row("Objective", Format("%.12g", objective));
  row("Primal residual (rel.)", Format("%.3e", primal_residual));
  row("Dual residual (rel.)", Format("%.3e", dual_residual));
  row("Duality gap (rel.)", Format("%.3e", gap));
  row("Setup time [s]", Format("%.6f", setup_time_s));
  row("Solve time [s]", Format("%.6f", solve_time_s));
  row("Total time [s]", Format("%.6f", setup_time_s + solve_time_s));
  return report;
}

void Solve(const Options& options, const Problem& problem, Solution* solution, Summary* summary) {
  const auto start = std::chrono::steady_clock::now();
  *summary = Summary();
  *solution = Solution();
  summary->backend = options.backend;
  summary->num_variables = problem.num_variables();
  summary->num_linear = problem.num_linear();
  summary->num_cones = problem.num_cones();
  std::string error;
  if (!options.IsValid(&error)) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "invalid options: " + error;
    return;
  }
  if (auto bad = ValidateProblem(problem)) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "invalid problem: " + *bad;
    return;
  }
  summary->setup_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  switch (options.backend) {
    case Backend::kNative:
      if (options.working_set && problem.num_cones() > 4 * options.working_set_initial_cones) {
        internal::SolveNativeOnWorkingSet(options, problem, solution, summary);
      } else {
        internal::SolveNative(options, problem, solution, summary);
      }
      break;
    case Backend::kIpopt:
      internal::SolveWithIpopt(options, problem, solution, summary);
      break;
  }
}

}  // namespace servotune::conic
