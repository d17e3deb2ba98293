// Geometric bisection for "the largest alpha such that a problem is feasible" (DESIGN.md §3.1, M
// ch. 7: the dichotomy on the performance weight alpha): alpha_ok (feasible) and alpha_ng (not
// feasible) bracket the threshold and the next trial is sqrt(alpha_ok * alpha_ng), until
// alpha_ng / alpha_ok <= tolerance (1.01 in the thesis). Each trial starts from the last feasible
// point (warm start). Feasibility must be monotone in alpha for the answer to be the threshold.
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::ccp {

struct FeasibilityResult {
  bool feasible = false;
  Eigen::VectorXd x;  // the feasible point found (used as the next warm start)
  std::string note;   // for the log, e.g. the CCP's brief report
};

// (alpha, warm start) -> feasible?, point. An error status stops the bisection.
using FeasibilityTest =
    std::function<StatusOr<FeasibilityResult>(double alpha, const Eigen::VectorXd& warm_start)>;

struct BisectionOptions {
  double alpha_min = 1.0;  // > 0
  double alpha_max = 10.0;
  double tolerance = 1.01;  // stop when alpha_ng / alpha_ok <= tolerance (> 1)
  int max_steps = 200;
  bool try_alpha_max_first = true;  // one trial at alpha_max (then done if feasible)

  bool IsValid(std::string* error) const;
};

struct BisectionStep {
  int step = 0;
  double alpha = 0;
  bool feasible = false;
  double alpha_ok = 0;  // bracket after this step
  double alpha_ng = 0;  // +inf until an infeasible alpha is seen
  double time_s = 0;
  std::string note;
};

struct BisectionSummary {
  bool feasible = false;        // some alpha (at least alpha_min) was feasible
  double alpha = 0;             // the largest feasible alpha found (alpha_ok)
  double alpha_infeasible = 0;  // smallest infeasible one (alpha_ng; +inf if alpha_max feasible)
  Eigen::VectorXd x;            // the point at alpha
  bool converged = false;       // bracket within tolerance, or alpha_max feasible
  std::vector<BisectionStep> steps;
  std::string message;
  double total_time_s = 0;

  std::string BriefReport() const;
  std::string FullReport() const;
};

// Invalid options or a failing test give an error status; an infeasible alpha_min is not an error
// (summary->feasible = false).
Status Bisect(const BisectionOptions& options, const FeasibilityTest& test,
              const Eigen::VectorXd& x0, BisectionSummary* summary);

}  // namespace servotune::ccp
