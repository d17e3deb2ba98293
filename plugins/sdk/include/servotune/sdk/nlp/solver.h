// Solving an nlp::Problem with Ipopt (primal-dual interior point with a filter line search), in the
// manner of ceres::Solve: Options in, Solution and Summary out. Ipopt finds a local optimum (a KKT
// point); for a convex problem that is the global one.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/nlp/problem.h"

namespace servotune::nlp {

enum class Termination {
  kConverged,   // KKT conditions met to Options::tolerance
  kAcceptable,  // met only to Options::acceptable_tolerance (Ipopt "solved to acceptable level")
  kInfeasible,  // Ipopt converged to a point of locally minimal infeasibility
  kDiverging,   // the iterates grew without bound (often: objective unbounded below)
  kIterationLimit,
  kTimeLimit,
  kEvaluationError,   // a callback returned false at the starting point or kept failing
  kNumericalFailure,  // restoration failure, step computation error, tiny steps, internal error
  kInvalidProblem,    // Problem::Validate or Options::IsValid failed; Summary::message says why
};
const char* TerminationName(Termination t);  // "converged", "acceptable", ...

enum class HessianMode {
  kAuto,           // exact when the problem gives a Hessian, otherwise limited-memory
  kExact,          // the problem's Hessian (an error when it has none)
  kLimitedMemory,  // L-BFGS even when a Hessian is given
};

struct Options {
  int max_iterations = 3000;
  double tolerance = 1e-8;             // Ipopt tol: relative KKT error (scaled)
  double constraint_tolerance = 1e-8;  // Ipopt constr_viol_tol: absolute, in the units of c and x
  // Ipopt relaxes each bound by min(1e-8, 0.1 * constraint_tolerance) * max(1, |bound|) (its
  // bound_relax_factor), which helps on degenerate problems; a solution may then sit that far
  // outside a bound. false: no relaxation.
  bool relax_bounds = true;
  double acceptable_tolerance = 1e-6;  // Ipopt acceptable_tol
  double time_limit_s = 0.0;           // wall clock; 0 = none
  HessianMode hessian = HessianMode::kAuto;
  int limited_memory_history = 6;  // L-BFGS pairs kept
  // Ipopt's barrier update: false = monotone (Fiacco-McCormick; Ipopt's default, robust for
  // nonconvex problems), true = adaptive (fewer iterations on convex problems).
  bool adaptive_barrier = false;
  // MUMPS fill-reducing ordering: approximate minimum fill (AMF) instead of MUMPS's automatic
  // choice, which here picks PORD and, on problems with many rows over a few dense columns (the
  // conic reformulation), builds dense fronts: 100x slower at 3000 cones.
  bool minimum_fill_ordering = true;
  // Ipopt's derivative_test at the start (its findings print when print_level > 0).
  bool check_derivatives = false;
  int print_level = 0;          // Ipopt console output, 0..12
  bool log_iterations = false;  // keep a per-iteration table in Summary::full_log

  bool IsValid(std::string* error) const;
};

struct Solution {
  Eigen::VectorXd x;            // the last iterate (the optimum when converged)
  double objective = 0.0;       // f(x)
  Eigen::VectorXd constraints;  // c(x)
  // Multipliers at x, with the sign convention of Ipopt's Lagrangian f + lambda'c:
  // lambda_i >= 0 where c_i is at its upper bound, <= 0 at its lower bound.
  Eigen::VectorXd lambda;
  Eigen::VectorXd z_lower;  // >= 0, bound multipliers of x >= x_lower
  Eigen::VectorXd z_upper;  // >= 0, of x <= x_upper
};

struct Summary {
  Termination termination = Termination::kNumericalFailure;
  std::string message;
  std::string ipopt_status;  // Ipopt's own status name, e.g. "Solve_Succeeded"
  int iterations = 0;
  double objective = 0.0;
  double constraint_violation = 0.0;  // unscaled, max norm
  double dual_infeasibility = 0.0;    // unscaled, max norm of the Lagrangian gradient
  double complementarity = 0.0;       // unscaled
  int objective_evaluations = 0;
  int constraint_evaluations = 0;
  double setup_time_s = 0.0;
  double solve_time_s = 0.0;
  int num_variables = 0;
  int num_constraints = 0;
  int jacobian_nonzeros = 0;
  int hessian_nonzeros = 0;  // 0 with the limited-memory approximation
  bool exact_hessian = false;
  std::string full_log;  // per-iteration table when Options::log_iterations

  bool IsSolutionUsable() const {
    return termination == Termination::kConverged || termination == Termination::kAcceptable;
  }
  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // a table a person reads
};

// x0 is the starting point (n entries; Ipopt moves it inside the bounds if it is not).
void Solve(const Options& options, const Problem& problem, const Eigen::VectorXd& x0,
           Solution* solution, Summary* summary);

}  // namespace servotune::nlp
