// Derivative-free local minimisation by the Nelder-Mead simplex (Lagarias et al. 1998 form:
// reflection 1, expansion 2, contraction 1/2, shrink 1/2), with an optional box enforced by
// projection of every trial point. The refinement step after ga::Solve, and the small
// non-smooth problems of the plugins (a minimum over a frequency grid is not differentiable).
// Options in, Summary out, as ga.h.
#pragma once

#include <Eigen/Dense>
#include <string>

#include "servotune/sdk/ga/ga.h"

namespace servotune::ga {

struct NelderMeadOptions {
  int max_evaluations = 2000;  // >= 1
  // The initial simplex: x0 and x0 + initial_step e_j (j = 1..n), flipped to -initial_step where
  // that leaves the box.
  double initial_step = 0.05;  // > 0, in the units of x
  // Converged when the simplex's extent max_j |x_j - x_best| <= x_tolerance and its cost spread
  // f_worst - f_best <= cost_tolerance.
  double x_tolerance = 1e-9;      // >= 0
  double cost_tolerance = 1e-12;  // >= 0

  bool IsValid(std::string* error) const;
};

enum class NelderMeadTermination {
  kConverged,        // both tolerances met
  kEvaluationLimit,  // max_evaluations spent; x is the best point found
  kInvalidProblem,
};
const char* TerminationName(NelderMeadTermination t);  // "converged", "evaluation_limit", ...

struct NelderMeadSummary {
  NelderMeadTermination termination = NelderMeadTermination::kInvalidProblem;
  std::string message;
  Eigen::VectorXd x;  // the best vertex
  double cost = 0.0;
  double initial_cost = 0.0;
  int iterations = 0;
  int evaluations = 0;
  double solve_time_s = 0.0;

  bool IsSolutionUsable() const {
    return termination == NelderMeadTermination::kConverged ||
           termination == NelderMeadTermination::kEvaluationLimit;
  }
  std::string BriefReport() const;
  std::string FullReport() const;
};

// Minimises cost from x0. lower / upper: empty for no box, else n entries each (lower <= upper);
// x0 is projected into the box first.
void NelderMead(const NelderMeadOptions& options, const CostFunction& cost,
                const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                const Eigen::VectorXd& upper, NelderMeadSummary* summary);

}  // namespace servotune::ga
