// Frequency-grid constraint screening (screening.h).
#include "servotune/sdk/ccp/screening.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>

#include "core/report_text.h"

namespace servotune::ccp {
namespace {

using ::servotune::internal::Clock;
using ::servotune::internal::Format;
using ::servotune::internal::Seconds;

// The points that join the working set: the violated points outside it, local maxima of the
// violation over the grid first (one per violated region, so a round covers many regions), then
// the others by decreasing violation; at most `limit`, each with its neighbours.
void AddViolatedPoints(const Eigen::VectorXd& violation, double tolerance, int limit,
                       int neighbours, std::vector<char>* in_set) {
  const int K = static_cast<int>(violation.size());
  std::vector<int> peaks, others;
  for (int k = 0; k < K; ++k) {
    if ((*in_set)[k] || !(violation[k] > tolerance)) continue;
    const bool peak = (k == 0 || violation[k] >= violation[k - 1]) &&
                      (k == K - 1 || violation[k] >= violation[k + 1]);
    (peak ? peaks : others).push_back(k);
  }
  const auto worst_first = [&](int a, int b) { return violation[a] > violation[b]; };
  std::sort(peaks.begin(), peaks.end(), worst_first);
  std::sort(others.begin(), others.end(), worst_first);
  peaks.insert(peaks.end(), others.begin(), others.end());
  if (static_cast<int>(peaks.size()) > limit) peaks.resize(limit);
  for (int k : peaks) {
    for (int j = std::max(0, k - neighbours); j <= std::min(K - 1, k + neighbours); ++j) {
      (*in_set)[j] = 1;
    }
  }
}

}  // namespace

bool ScreeningOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (initial_stride < 1) {
    return fail("initial_stride: " + std::to_string(initial_stride) + " is not positive");
  }
  if (max_points_per_round < 1) {
    return fail("max_points_per_round: " + std::to_string(max_points_per_round) +
                " is not positive");
  }
  if (neighbours < 0) return fail("neighbours: " + std::to_string(neighbours) + " is negative");
  if (!(violation_tolerance >= 0)) {
    return fail(Format("violation_tolerance: %g is negative", violation_tolerance));
  }
  if (max_rounds < 1) return fail("max_rounds: " + std::to_string(max_rounds) + " is not positive");
  std::string solver_error;
  if (!solver.IsValid(&solver_error)) return fail("solver." + solver_error);
  return true;
}

std::string ScreeningSummary::BriefReport() const {
  return Format("screening: %s after %d rounds, working set %d of %d points, %.3f s",
                converged ? "converged" : "not converged", static_cast<int>(rounds.size()),
                static_cast<int>(working_set.size()), grid_size, total_time_s);
}

std::string ScreeningSummary::FullReport() const {
  std::string r = BriefReport() + "\n";
  if (!message.empty()) r += "  " + message + "\n";
  r += " round  working set  violated  max violation  solver its  solver time [s]  termination\n";
  for (const ScreeningRound& round : rounds) {
    r += Format("%6d %12d %9d %14.3e %11d %16.6f  %s\n", round.round, round.working_set_size,
                round.violated_points, round.max_violation, round.solver_iterations,
                round.solver_time_s, conic::TerminationName(round.termination));
  }
  return r;
}

void SolveScreened(const ScreeningOptions& options, GridProblem& problem, conic::Solution* solution,
                   ScreeningSummary* summary) {
  const Clock::time_point start = Clock::now();
  *summary = ScreeningSummary();
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "options." + error;
    return;
  }
  const int K = problem.grid_size();
  const int n = problem.num_variables();
  summary->grid_size = K;
  if (K < 1) {
    summary->message = "grid_size: " + std::to_string(K) + " is not positive";
    return;
  }

  // The initial working set: every stride-th point, the last point, and the plugin's seeds.
  std::vector<char> in_set(K, 0);
  for (int k = 0; k < K; k += options.initial_stride) in_set[k] = 1;
  in_set[K - 1] = 1;
  for (int k : problem.SeedPoints()) {
    if (k < 0 || k >= K) {
      summary->message = Format("seed point %d is outside the grid of %d points", k, K);
      return;
    }
    in_set[k] = 1;
  }

  Eigen::VectorXd violation(K);
  std::vector<int> points;
  for (int round = 1; round <= options.max_rounds; ++round) {
    points.clear();
    for (int k = 0; k < K; ++k) {
      if (in_set[k]) points.push_back(k);
    }
    conic::Problem subproblem(n);
    if (Status s = problem.Build(points, &subproblem); !s.ok()) {
      summary->message = "building the problem on the working set: " + s.ToString();
      summary->working_set = points;
      summary->total_time_s = Seconds(start);
      return;
    }
    conic::Solve(options.solver, subproblem, solution, &summary->last_solve);
    ScreeningRound log;
    log.round = round;
    log.working_set_size = static_cast<int>(points.size());
    log.solver_iterations = summary->last_solve.iterations;
    log.solver_time_s = summary->last_solve.setup_time_s + summary->last_solve.solve_time_s;
    log.termination = summary->last_solve.termination;
    if (!summary->last_solve.IsSolutionUsable()) {
      summary->rounds.push_back(log);
      summary->working_set = points;
      summary->message = Format("round %d: the solve on %d points ended %s", round,
                                log.working_set_size, conic::TerminationName(log.termination));
      if (log.termination == conic::Termination::kInfeasible) {
        summary->message += " (a subset of the constraints is infeasible, so the full grid is too)";
      }
      summary->total_time_s = Seconds(start);
      return;
    }
    problem.Violation(solution->x, violation);
    log.max_violation = violation.maxCoeff();
    for (int k = 0; k < K; ++k) {
      if (!in_set[k] && violation[k] > options.violation_tolerance) ++log.violated_points;
    }
    summary->rounds.push_back(log);
    if (log.violated_points == 0) {
      summary->converged = true;
      break;
    }
    AddViolatedPoints(violation, options.violation_tolerance, options.max_points_per_round,
                      options.neighbours, &in_set);
  }
  summary->working_set = points;
  if (!summary->converged) {
    summary->message = Format("points still violated after %d rounds", options.max_rounds);
  }
  summary->total_time_s = Seconds(start);
}

}  // namespace servotune::ccp
