// The CCP engine (ccp.h).
#include "servotune/sdk/ccp/ccp.h"

#include <algorithm>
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

// Trust-region scale s_i: > 0 and finite = bounded variable; the rest are left free.
bool Bounded(double scale) { return scale > 0 && std::isfinite(scale); }

// |x_i - x_k,i| <= r s_i as rows  x_i <= x_k,i + r s_i  and  -x_i <= -(x_k,i - r s_i).
void AddTrustRegion(const Eigen::VectorXd& x_k, double radius, const Eigen::VectorXd& scale,
                    conic::Problem* problem) {
  const int n = static_cast<int>(x_k.size());
  int rows = 0;
  for (int i = 0; i < n; ++i) rows += Bounded(scale[i]) ? 2 : 0;
  if (rows == 0) return;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(rows, n);
  Eigen::VectorXd h(rows);
  int row = 0;
  for (int i = 0; i < n; ++i) {
    if (!Bounded(scale[i])) continue;
    G(row, i) = 1.0;
    h[row++] = x_k[i] + radius * scale[i];
    G(row, i) = -1.0;
    h[row++] = -(x_k[i] - radius * scale[i]);
  }
  problem->AddLinear("trust region", std::move(G), std::move(h));
}

// |x - x_k|_inf in trust-region units, over the bounded variables.
double ScaledStep(const Eigen::VectorXd& x, const Eigen::VectorXd& x_k,
                  const Eigen::VectorXd& scale) {
  double step = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    if (Bounded(scale[i])) step = std::max(step, std::abs(x[i] - x_k[i]) / scale[i]);
  }
  return step;
}

// The subproblem at x_k restricted to grid points, with the trust region, for screening.
class TrustRegionGrid : public GridProblem {
 public:
  TrustRegionGrid(Convexification& convexification, const Eigen::VectorXd& x_k, double radius,
                  const Eigen::VectorXd& scale, const std::vector<int>& previous_working_set)
      : c_(convexification),
        x_k_(x_k),
        radius_(radius),
        scale_(scale),
        previous_(previous_working_set) {}

  int num_variables() const override { return c_.num_variables(); }
  int grid_size() const override { return c_.grid_size(); }
  Status Build(std::span<const int> points, conic::Problem* problem) override {
    if (Status s = c_.ConvexifyOnPoints(x_k_, points, problem); !s.ok()) return s;
    AddTrustRegion(x_k_, radius_, scale_, problem);
    objective_ = problem->objective();
    return Status::Ok();
  }
  // c of the last subproblem built (the same for every working set at one x_k).
  const Eigen::VectorXd& objective() const { return objective_; }
  void Violation(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> violation) override {
    c_.SubproblemViolation(x_k_, x, violation);
  }
  std::vector<int> SeedPoints() override {
    std::vector<int> seeds = c_.SeedPoints(x_k_);
    seeds.insert(seeds.end(), previous_.begin(), previous_.end());
    return seeds;
  }

 private:
  Convexification& c_;
  const Eigen::VectorXd& x_k_;
  const double radius_;
  const Eigen::VectorXd& scale_;
  const std::vector<int>& previous_;
  Eigen::VectorXd objective_;
};

}  // namespace

Status Convexification::Convexify(const Eigen::VectorXd&, conic::Problem*) {
  return Status(StatusCode::kInternal, "Convexify is not implemented by this convexification");
}

Status Convexification::ConvexifyOnPoints(const Eigen::VectorXd&, std::span<const int>,
                                          conic::Problem*) {
  return Status(StatusCode::kInternal,
                "ConvexifyOnPoints is not implemented by this convexification");
}

void Convexification::SubproblemViolation(const Eigen::VectorXd&, const Eigen::VectorXd&,
                                          Eigen::Ref<Eigen::VectorXd> violation) {
  violation.setZero();
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged:
      return "converged";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kTrustRegionCollapsed:
      return "trust_region_collapsed";
    case Termination::kInfeasible:
      return "infeasible";
    case Termination::kSubproblemFailed:
      return "subproblem_failed";
    case Termination::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

bool Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (max_iterations < 1) {
    return fail("max_iterations: " + std::to_string(max_iterations) + " is not positive");
  }
  if (!(relative_tolerance >= 0)) {
    return fail(Format("relative_tolerance: %g is negative", relative_tolerance));
  }
  if (!(objective_floor > 0)) {
    return fail(Format("objective_floor: %g is not positive", objective_floor));
  }
  if (!(feasibility_tolerance >= 0)) {
    return fail(Format("feasibility_tolerance: %g is negative", feasibility_tolerance));
  }
  if (!(min_trust_radius > 0 && min_trust_radius <= initial_trust_radius &&
        initial_trust_radius <= max_trust_radius && std::isfinite(max_trust_radius))) {
    return fail(
        Format("initial_trust_radius: %g is not within [min_trust_radius %g, "
               "max_trust_radius %g]",
               initial_trust_radius, min_trust_radius, max_trust_radius));
  }
  for (int i = 0; i < trust_region_scale.size(); ++i) {
    if (std::isnan(trust_region_scale[i]) || trust_region_scale[i] < 0) {
      return fail(Format("trust_region_scale[%d]: %g is not a non-negative scale", i,
                         trust_region_scale[i]));
    }
  }
  if (!(shrink_factor > 0 && shrink_factor < 1)) {
    return fail(Format("shrink_factor: %g is not in (0, 1)", shrink_factor));
  }
  if (!(grow_factor >= 1)) return fail(Format("grow_factor: %g is less than 1", grow_factor));
  if (!(poor_ratio <= good_ratio)) {
    return fail(Format("poor_ratio: %g is greater than good_ratio %g", poor_ratio, good_ratio));
  }
  std::string sub;
  if (!solver.IsValid(&sub)) return fail("solver." + sub);
  ScreeningOptions screening_check = screening;
  screening_check.solver = solver;
  if (!screening_check.IsValid(&sub)) return fail("screening." + sub);
  return true;
}

std::string Summary::BriefReport() const {
  return Format("ccp: %s after %d iterations, f %.10g -> %.10g, violation %.2e, %.3f s",
                TerminationName(termination), iterations, initial_objective, final_objective,
                final_violation, total_time_s);
}

std::string Summary::FullReport() const {
  std::string r = BriefReport() + "\n";
  if (!message.empty()) r += "  " + message + "\n";
  r += Format("  solver: %d iterations, %.6f s\n", solver_iterations, solver_time_s);
  r += " iter  objective          violation  model dec   actual dec  step       radius     "
       "ok  its  time [s]   points  rounds  solver\n";
  for (const IterationLog& e : log) {
    r += Format("%5d  %+.10e %9.2e %+10.3e %+10.3e %10.3e %10.3e  %c %4d %10.6f %7d %6d  %s\n",
                e.iteration, e.objective, e.violation, e.model_decrease, e.actual_decrease, e.step,
                e.trust_radius, e.accepted ? 'y' : 'n', e.solver_iterations, e.solver_time_s,
                e.working_set_size, e.screening_rounds,
                conic::TerminationName(e.solver_termination));
  }
  return r;
}

void Solve(const Options& options, Convexification& problem, Eigen::VectorXd* x, Summary* summary) {
  const Clock::time_point start = Clock::now();
  *summary = Summary();
  const int n = problem.num_variables();
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "options." + error;
    return;
  }
  if (x->size() != n || !x->allFinite()) {
    summary->message =
        x->size() != n ? Format("x: has %d entries, expected %d", static_cast<int>(x->size()), n)
                       : std::string("x: the starting point is not finite");
    return;
  }
  if (options.trust_region_scale.size() != 0 && options.trust_region_scale.size() != n) {
    summary->message = Format("options.trust_region_scale: has %d entries, expected %d",
                              static_cast<int>(options.trust_region_scale.size()), n);
    return;
  }
  const Eigen::VectorXd scale = options.trust_region_scale.size() ? options.trust_region_scale
                                                                  : Eigen::VectorXd::Ones(n).eval();
  const bool screened = options.use_screening && problem.grid_size() > 0;
  ScreeningOptions screening = options.screening;
  screening.solver = options.solver;

  double f = problem.Objective(*x);
  double violation = problem.Violation(*x);
  bool feasible = violation <= options.feasibility_tolerance;
  summary->initial_objective = f;
  double radius = options.initial_trust_radius;
  std::vector<int> working_set;
  conic::Solution solution;
  summary->termination = Termination::kIterationLimit;

  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    IterationLog entry;
    entry.iteration = iteration;
    entry.trust_radius = radius;
    conic::Summary solve;
    Eigen::VectorXd c;  // the subproblem's objective, for the predicted decrease c'(x_k - x)
    if (screened) {
      TrustRegionGrid grid(problem, *x, radius, scale, working_set);
      ScreeningSummary screening_summary;
      SolveScreened(screening, grid, &solution, &screening_summary);
      c = grid.objective();
      solve = screening_summary.last_solve;
      working_set = screening_summary.working_set;
      entry.working_set_size = static_cast<int>(working_set.size());
      entry.screening_rounds = static_cast<int>(screening_summary.rounds.size());
      for (const ScreeningRound& round : screening_summary.rounds) {
        entry.solver_iterations += round.solver_iterations;
        entry.solver_time_s += round.solver_time_s;
      }
      if (!screening_summary.converged && solve.IsSolutionUsable()) {
        solve.termination = conic::Termination::kIterationLimit;  // screening rounds ran out
        solve.message = screening_summary.message;
      }
      if (!screening_summary.message.empty()) solve.message = screening_summary.message;
    } else {
      conic::Problem subproblem(n);
      if (Status s = problem.Convexify(*x, &subproblem); !s.ok()) {
        summary->termination = Termination::kSubproblemFailed;
        summary->message =
            Format("iteration %d: building the subproblem: %s", iteration, s.ToString().c_str());
        break;
      }
      AddTrustRegion(*x, radius, scale, &subproblem);
      conic::Solve(options.solver, subproblem, &solution, &solve);
      c = subproblem.objective();
      entry.solver_iterations = solve.iterations;
      entry.solver_time_s = solve.setup_time_s + solve.solve_time_s;
    }
    entry.solver_termination = solve.termination;
    summary->iterations = iteration;
    summary->solver_iterations += entry.solver_iterations;
    summary->solver_time_s += entry.solver_time_s;

    if (!solve.IsSolutionUsable()) {
      summary->log.push_back(entry);
      if (solve.termination == conic::Termination::kInfeasible && !feasible) {
        summary->termination = Termination::kInfeasible;
        summary->message = Format(
            "iteration %d: the convexified problem at the (infeasible) iterate is infeasible",
            iteration);
        break;
      }
      // A failed solve is not a verdict on x_k: retry on a smaller trust region.
      radius *= options.shrink_factor;
      if (radius < options.min_trust_radius) {
        summary->termination = Termination::kSubproblemFailed;
        summary->message = Format("iteration %d: the conic solver ended %s: %s", iteration,
                                  conic::TerminationName(solve.termination), solve.message.c_str());
        break;
      }
      continue;
    }

    const Eigen::VectorXd& candidate = solution.x;
    const double f_new = problem.Objective(candidate);
    const double violation_new = problem.Violation(candidate);
    const bool feasible_new = violation_new <= options.feasibility_tolerance;
    entry.objective = f_new;
    entry.violation = violation_new;
    entry.model_decrease = c.size() == n ? c.dot(*x - candidate) : 0.0;
    entry.actual_decrease = f - f_new;
    entry.step = ScaledStep(candidate, *x, scale);
    entry.x = candidate;
    // Accepted: feasible and not worse (monotone), or, from an infeasible point, less violated.
    // "Not worse" allows rounding: a few ulps of f.
    const double roundoff =
        8 * std::numeric_limits<double>::epsilon() * std::max(std::abs(f), options.objective_floor);
    entry.accepted = feasible ? (feasible_new && f_new <= f + roundoff)
                              : (feasible_new || violation_new < violation);
    summary->log.push_back(entry);
    if (!entry.accepted) {
      radius *= options.shrink_factor;
      if (radius < options.min_trust_radius) {
        summary->termination = Termination::kTrustRegionCollapsed;
        summary->message = Format(
            "iteration %d: the trust radius fell below %g; no step improves the true problem",
            iteration, options.min_trust_radius);
        break;
      }
      continue;
    }
    const double predicted = entry.model_decrease;
    const double ratio = predicted > 0 ? entry.actual_decrease / predicted : 1.0;
    const bool at_boundary = entry.step >= 0.9 * radius;
    const bool was_feasible = feasible;
    *x = candidate;
    f = f_new;
    violation = violation_new;
    feasible = feasible_new;
    if (ratio < options.poor_ratio) {
      radius = std::max(options.min_trust_radius, radius * options.shrink_factor);
    } else if (ratio > options.good_ratio && at_boundary) {
      radius = std::min(options.max_trust_radius, radius * options.grow_factor);
    }
    if (was_feasible && feasible && !at_boundary &&
        entry.actual_decrease <=
            options.relative_tolerance *
                std::max(std::abs(f + entry.actual_decrease), options.objective_floor)) {
      summary->termination = Termination::kConverged;
      break;
    }
  }
  if (summary->termination == Termination::kIterationLimit && summary->message.empty()) {
    summary->message = Format("stopped after %d iterations", options.max_iterations);
  }
  if (!feasible && summary->termination != Termination::kSubproblemFailed) {
    summary->termination = Termination::kInfeasible;
    summary->message += (summary->message.empty() ? "" : "; ") +
                        Format("no truly feasible iterate (violation %.3e)", violation);
  }
  summary->final_objective = f;
  summary->final_violation = violation;
  summary->feasible = feasible;
  summary->total_time_s = Seconds(start);
}

}  // namespace servotune::ccp
