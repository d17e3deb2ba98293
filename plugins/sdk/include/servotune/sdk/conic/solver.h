// Solving a conic::Problem (DESIGN.md §4), in the manner of ceres::Solve: Options in, Solution and
// Summary out. Backends: the native primal-dual interior-point method (few variables, many small
// cones) and Ipopt (smooth reformulation), behind this one call.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/conic/problem.h"

namespace servotune::conic {

enum class Backend { kNative, kIpopt };
const char* BackendName(Backend b);  // "native", "ipopt"

enum class Termination {
  kConverged,       // optimal to the tolerances
  kInfeasible,      // primal infeasible, with a certificate in Solution
  kUnbounded,       // dual infeasible (objective unbounded below), with a certificate
  kIterationLimit,  // Options::max_iterations reached
  kTimeLimit,       // Options::time_limit_s reached
  kNumericalFailure,
  kInvalidProblem,  // sizes, NaN/Inf in the data; Summary::message says which
};
const char* TerminationName(Termination t);  // "converged", "infeasible", "time_limit", ...

struct Options {
  Backend backend = Backend::kNative;
  int max_iterations = 100;
  double feasibility_tolerance = 1e-9;  // relative primal and dual residual
  double gap_tolerance = 1e-9;          // relative duality gap
  // Native: above this many variables the normal equations go to CHOLMOD instead of dense Eigen
  // LDLT.
  int dense_schur_max_variables = 200;
  // Wall-clock limit of the solve [s], 0 = none; reaching it ends with Termination::kTimeLimit.
  double time_limit_s = 0.0;
  // Native, few variables and many cones: solve on a working set of the cones, add the cones
  // violated at its answer (the worst first, up to cones_per_round), repeat until none is; the
  // answer is the whole problem's optimum (a relaxation whose optimum is feasible). Infeasibility
  // is certified by the relaxation; an unbounded relaxation falls back to all cones.
  bool working_set = false;
  int working_set_initial_cones = 64;  // an even spread of the cones to start from (at least 2n)
  int working_set_cones_per_round = 32;
  bool log_iterations = false;  // keep a per-iteration table in Summary::full_log

  bool IsValid(std::string* error) const;
};

struct Solution {
  Eigen::VectorXd x;         // primal point (valid when converged)
  Eigen::VectorXd z_linear;  // multipliers of the linear rows, >= 0
  Eigen::MatrixXd z_cones;   // num_cones x 3 multipliers (t, re, im), each in Q^3
  double objective = 0.0;    // c'x

  // kInfeasible: z_linear/z_cones above hold a Farkas certificate y >= 0 (in the dual cone) with
  //   G_all' y = 0 and h_all' y < 0 (here h_all' y = -1 after normalisation).
  // kUnbounded: certificate_x is a direction d with c'd = -1 and G d <= 0, (g'd, Re A d, Im A d)
  //   in Q^3 for every cone (so x + s d stays feasible for s >= 0 and c'x -> -inf).
  Eigen::VectorXd certificate_x;
};

struct Summary {
  Backend backend = Backend::kNative;
  Termination termination = Termination::kNumericalFailure;
  std::string message;
  int iterations = 0;
  double objective = 0.0;
  double primal_residual = 0.0;  // relative
  double dual_residual = 0.0;    // relative
  double gap = 0.0;              // relative duality gap
  double setup_time_s = 0.0;
  double solve_time_s = 0.0;
  int num_variables = 0;
  int num_linear = 0;
  int num_cones = 0;
  std::string full_log;        // per-iteration table when Options::log_iterations
  int working_set_rounds = 0;  // Options::working_set: solves made (0 = not used)
  int working_set_cones = 0;   // cones in the final working set
  std::string
      linear_solver;  // native: how the normal equations were solved ("dense LLT", "CHOLMOD")

  bool IsSolutionUsable() const { return termination == Termination::kConverged; }
  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // a table a person reads
};

void Solve(const Options& options, const Problem& problem, Solution* solution, Summary* summary);

}  // namespace servotune::conic
