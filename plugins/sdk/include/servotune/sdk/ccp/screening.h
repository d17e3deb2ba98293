// Frequency-grid constraint screening (DESIGN.md §4): a convex problem whose constraints live on a
// grid of K points (frequencies, or cases x frequencies flattened) is solved on a working set W of
// points only; the constraints of every point are then evaluated at the answer, the violated points
// (the worst first, with their grid neighbours) join W, and the solve repeats until no point is
// violated. W only grows and the problem on W is a relaxation of the full one, so the final answer
// is feasible for all K points and optimal for a relaxation: it is the full-grid optimum (to the
// solver's tolerance and `violation_tolerance`).
#pragma once

#include <Eigen/Dense>
#include <span>
#include <string>
#include <vector>

#include "servotune/sdk/conic/problem.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/status.h"

namespace servotune::ccp {

// What a plugin describes: the constraint families over a grid.
class GridProblem {
 public:
  virtual ~GridProblem() = default;
  virtual int num_variables() const = 0;
  virtual int grid_size() const = 0;  // K
  // Fills `problem` (arriving empty, with num_variables() variables) with the objective, every
  // point-independent row, and the constraint families restricted to `points` (sorted, distinct).
  virtual Status Build(std::span<const int> points, conic::Problem* problem) = 0;
  // violation[k] >= 0: the largest violation of the constraints of grid point k at x (0 when they
  // hold), in the units of the constraints, for all K points.
  virtual void Violation(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> violation) = 0;
  // Points to start from besides the stride (e.g. the extremes of the data: the peak of a
  // disturbance, the minimum of |1 + L|). Default none.
  virtual std::vector<int> SeedPoints() { return {}; }
};

struct ScreeningOptions {
  int initial_stride = 50;         // W starts with every stride-th point, the last one, and seeds
  int max_points_per_round = 200;  // violated points added per round (local maxima first)
  int neighbours = 1;              // and this many grid neighbours on each side of each
  double violation_tolerance = 1e-7;  // a point is violated when its violation exceeds this
  int max_rounds = 50;
  conic::Options solver;  // for every solve on a working set

  bool IsValid(std::string* error) const;
};

struct ScreeningRound {
  int round = 0;
  int working_set_size = 0;  // points in W for this solve
  int violated_points = 0;   // points outside W violated at the answer
  double max_violation = 0;  // over all K points
  int solver_iterations = 0;
  double solver_time_s = 0;  // setup + solve
  conic::Termination termination = conic::Termination::kNumericalFailure;
};

struct ScreeningSummary {
  bool converged = false;  // no point violated, the last solve converged
  std::string message;
  int grid_size = 0;
  std::vector<int> working_set;  // final W, sorted
  std::vector<ScreeningRound> rounds;
  conic::Summary last_solve;  // of the final working set
  double total_time_s = 0;    // including building and violation checks

  std::string BriefReport() const;
  std::string FullReport() const;
};

// Solves `problem` by screening. `solution` is the solution on the final working set (its
// multipliers refer to that problem's rows). Stops after max_rounds, or when a solve fails.
void SolveScreened(const ScreeningOptions& options, GridProblem& problem, conic::Solution* solution,
                   ScreeningSummary* summary);

}  // namespace servotune::ccp
