// Geometric bisection on alpha (bisection.h).
#include "servotune/sdk/ccp/bisection.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/report_text.h"

namespace servotune::ccp {
namespace {

using ::servotune::internal::Clock;
using ::servotune::internal::Format;
using ::servotune::internal::Seconds;
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

bool BisectionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!(alpha_min > 0 && std::isfinite(alpha_min))) {
    return fail(Format("alpha_min: %g is not a positive number", alpha_min));
  }
  if (!(alpha_max >= alpha_min && std::isfinite(alpha_max))) {
    return fail(Format("alpha_max: %g is less than alpha_min %g", alpha_max, alpha_min));
  }
  if (!(tolerance > 1)) return fail(Format("tolerance: %g is not greater than 1", tolerance));
  if (max_steps < 1) return fail("max_steps: " + std::to_string(max_steps) + " is not positive");
  return true;
}

std::string BisectionSummary::BriefReport() const {
  if (!feasible) return "bisection: infeasible at alpha_min";
  return Format("bisection: alpha = %.6g (infeasible at %.6g, ratio %.5f), %d steps, %.3f s", alpha,
                alpha_infeasible, alpha_infeasible / alpha, static_cast<int>(steps.size()),
                total_time_s);
}

std::string BisectionSummary::FullReport() const {
  std::string r = BriefReport() + "\n";
  if (!message.empty()) r += "  " + message + "\n";
  r += " step  alpha          feasible  alpha_ok       alpha_ng       time [s]  note\n";
  for (const BisectionStep& s : steps) {
    r += Format("%5d  %.8e  %-8s  %.8e  %.8e  %8.4f  %s\n", s.step, s.alpha,
                s.feasible ? "yes" : "no", s.alpha_ok, s.alpha_ng, s.time_s, s.note.c_str());
  }
  return r;
}

Status Bisect(const BisectionOptions& options, const FeasibilityTest& test,
              const Eigen::VectorXd& x0, BisectionSummary* summary) {
  const Clock::time_point start = Clock::now();
  *summary = BisectionSummary();
  std::string error;
  if (!options.IsValid(&error)) {
    const auto colon = error.find(':');
    return InvalidArgument(error.substr(0, colon), error.substr(colon + 2));
  }
  if (!test) return InvalidArgument("test", "is not set");

  double alpha_ok = 0.0, alpha_ng = kInf;
  Eigen::VectorXd warm_start = x0;
  // One trial: records the step and moves the bracket.
  auto trial = [&](double alpha) -> StatusOr<bool> {
    const Clock::time_point t0 = Clock::now();
    StatusOr<FeasibilityResult> result = test(alpha, warm_start);
    if (!result.ok()) return result.status();
    BisectionStep step;
    step.step = static_cast<int>(summary->steps.size()) + 1;
    step.alpha = alpha;
    step.feasible = result->feasible;
    step.note = result->note;
    if (result->feasible) {
      alpha_ok = alpha;
      if (result->x.size()) warm_start = result->x;  // the next trial starts here
      summary->x = warm_start;
    } else {
      alpha_ng = alpha;
    }
    step.alpha_ok = alpha_ok;
    step.alpha_ng = alpha_ng;
    step.time_s = Seconds(t0);
    summary->steps.push_back(step);
    return result->feasible;
  };
  auto finish = [&](const std::string& message) {
    summary->feasible = alpha_ok > 0;
    summary->alpha = alpha_ok;
    summary->alpha_infeasible = alpha_ng;
    summary->message = message;
    summary->total_time_s = Seconds(start);
    return Status::Ok();
  };

  StatusOr<bool> ok = trial(options.alpha_min);
  if (!ok.ok()) return ok.status();
  if (!*ok) return finish(Format("infeasible already at alpha_min = %g", options.alpha_min));
  if (options.alpha_max == options.alpha_min) {
    summary->converged = true;
    return finish("alpha_min = alpha_max is feasible");
  }
  if (options.try_alpha_max_first) {
    ok = trial(options.alpha_max);
    if (!ok.ok()) return ok.status();
    if (*ok) {
      summary->converged = true;
      return finish(Format("feasible at alpha_max = %g", options.alpha_max));
    }
  } else {
    alpha_ng = options.alpha_max;  // taken as infeasible without a trial
  }
  while (alpha_ng / alpha_ok > options.tolerance) {
    if (static_cast<int>(summary->steps.size()) >= options.max_steps) {
      return finish(Format("stopped after %d steps with alpha_ng / alpha_ok = %.6g",
                           options.max_steps, alpha_ng / alpha_ok));
    }
    ok = trial(std::sqrt(alpha_ok * alpha_ng));  // geometric midpoint
    if (!ok.ok()) return ok.status();
  }
  summary->converged = true;
  return finish("");
}

}  // namespace servotune::ccp
