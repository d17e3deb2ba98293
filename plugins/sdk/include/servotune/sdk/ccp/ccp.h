// The sequential convexification (concave-convex procedure, CCP) engine shared by the peak-filter
// (DESIGN.md §3.1, M ch. 7) and resonant-filter (§3.2, M ch. 6) plugins.
//
// A plugin's problem is  minimise f(x) s.t. its constraints, where every nonconvex part is a
// difference of convex functions. At an iterate x_k the plugin builds the convex subproblem: the
// convex parts exact, the concave parts linearised at x_k (e.g. (7.26)-(7.28): |w| >= Re(conj(w_k)
// / |w_k| * w)), objective linearised too, as a conic::Problem. The engine adds a trust region
// |x_i - x_k,i| <= r s_i (linear rows), solves, and judges the candidate by the TRUE objective and
// constraints (callbacks): a step is accepted only when it is truly feasible and does not increase
// f (from an infeasible start: when it reduces the violation), so accepted objectives are
// monotone. r shrinks after a rejected step or a poor prediction and grows after a well-predicted
// step that reached the trust-region boundary. Stops when an accepted step inside the trust region
// improves f by less than relative_tolerance (0.1 %, the stop rule of §3.2), at the iteration cap,
// or when r collapses.
//
// With grid_size() > 0 every subproblem is solved by frequency-grid screening (screening.h), the
// working set of one iteration seeding the next.
#pragma once

#include <Eigen/Dense>
#include <span>
#include <string>
#include <vector>

#include "servotune/sdk/ccp/screening.h"
#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/status.h"

namespace servotune::ccp {

// What the plugin supplies.
class Convexification {
 public:
  virtual ~Convexification() = default;
  virtual int num_variables() const = 0;
  // The true objective f(x) (minimised) and the true constraint violation (>= 0; 0 = feasible).
  virtual double Objective(const Eigen::VectorXd& x) = 0;
  virtual double Violation(const Eigen::VectorXd& x) = 0;

  // Without screening (grid_size() == 0): fills `subproblem` (arriving empty) with the convex
  // subproblem at x_k.
  virtual Status Convexify(const Eigen::VectorXd& x_k, conic::Problem* subproblem);

  // With screening: the number of grid points K (> 0 enables it), the subproblem at x_k restricted
  // to `points`, and the violation of the subproblem's constraints of every grid point at x.
  virtual int grid_size() const { return 0; }
  virtual Status ConvexifyOnPoints(const Eigen::VectorXd& x_k, std::span<const int> points,
                                   conic::Problem* subproblem);
  virtual void SubproblemViolation(const Eigen::VectorXd& x_k, const Eigen::VectorXd& x,
                                   Eigen::Ref<Eigen::VectorXd> violation);
  virtual std::vector<int> SeedPoints(const Eigen::VectorXd& /*x_k*/) { return {}; }
};

struct Options {
  int max_iterations = 50;
  // Converged when an accepted step inside the trust region gives
  // f_k - f_k+1 <= relative_tolerance * max(|f_k|, objective_floor).
  double relative_tolerance = 1e-3;
  double objective_floor = 1e-12;
  double feasibility_tolerance = 1e-7;  // true violation allowed in an accepted iterate
  // Trust region |x_i - x_k,i| <= r * trust_region_scale[i]; empty scale = all ones; an infinite
  // entry leaves that variable out (e.g. an epigraph variable).
  double initial_trust_radius = 1.0;
  Eigen::VectorXd trust_region_scale;
  double min_trust_radius = 1e-9;
  double max_trust_radius = 1e6;
  double shrink_factor = 0.25;  // r after a rejected step or a poor prediction
  double grow_factor = 2.0;     // r after a good prediction at the boundary
  double poor_ratio = 0.25;     // actual / predicted decrease below this: shrink
  double good_ratio = 0.75;     // above this (and at the boundary): grow
  bool use_screening = true;    // when the convexification has a grid
  ScreeningOptions screening;   // its solver field is replaced by `solver`
  conic::Options solver;

  bool IsValid(std::string* error) const;
};

enum class Termination {
  kConverged,
  kIterationLimit,
  kTrustRegionCollapsed,  // r < min_trust_radius after rejected steps: x is the last accepted
  kInfeasible,            // started infeasible and could not reach a feasible point
  kSubproblemFailed,      // the conic solver failed (Summary::message says how)
  kInvalidInput,
};
const char* TerminationName(Termination t);

struct IterationLog {
  int iteration = 0;
  double objective = 0;        // true f at the candidate
  double violation = 0;        // true violation at the candidate
  double model_decrease = 0;   // c'(x_k - x_candidate) of the subproblem
  double actual_decrease = 0;  // f(x_k) - f(x_candidate)
  double step = 0;             // |x_candidate - x_k|_inf in trust-region units
  double trust_radius = 0;     // r used for this subproblem
  bool accepted = false;
  int solver_iterations = 0;
  double solver_time_s = 0;
  int working_set_size = 0;  // with screening: final working set; else the grid is not used
  int screening_rounds = 0;
  conic::Termination solver_termination = conic::Termination::kNumericalFailure;
  Eigen::VectorXd x;  // the candidate (empty when the conic solve gave no usable solution)
};

struct Summary {
  Termination termination = Termination::kInvalidInput;
  std::string message;
  int iterations = 0;  // subproblems solved
  double initial_objective = 0;
  double final_objective = 0;
  double final_violation = 0;
  bool feasible = false;  // final x is truly feasible
  int solver_iterations = 0;
  double solver_time_s = 0;
  double total_time_s = 0;
  std::vector<IterationLog> log;

  std::string BriefReport() const;
  std::string FullReport() const;  // with the per-iteration table
};

// x: in, the starting point; out, the last accepted iterate.
void Solve(const Options& options, Convexification& problem, Eigen::VectorXd* x, Summary* summary);

}  // namespace servotune::ccp
