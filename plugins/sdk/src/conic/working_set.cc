// Few variables, many cones: at the optimum of a problem with n variables at most n cones (with
// the linear rows) need to be active, the others only have to hold. So the native IPM first solves
// on a working set W of the cones -- a relaxation, every linear row kept --, evaluates every cone
// at that answer, adds the violated ones (the worst first) and solves again, until no cone is
// violated. The relaxation's optimum is then feasible for the whole problem, hence its optimum,
// with zero multipliers on the cones outside W (they hold, so complementarity holds).
// - An infeasible relaxation proves the whole problem infeasible: its Farkas certificate, padded
//   with zeros, is one for the whole problem.
// - An unbounded relaxation proves nothing (the cones left out may bound it): the whole problem is
//   then solved directly, as it is when a round fails or the set stops shrinking the work.
// This is the conic-level form of the grid screening in ccp/screening.h: that one knows the
// frequency grid and grows W by grid neighbours; this one knows only the cones.
#include "conic/working_set.h"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <vector>

#include "conic/native_ipm.h"
#include "core/report_text.h"

namespace servotune::conic::internal {
namespace {

using ::servotune::internal::Format;

struct ConeRef {
  int block;
  int row;
};

// The problem restricted to the cones `set` (sorted by block, then row), all linear rows kept.
Problem Restrict(const Problem& problem, const std::vector<ConeRef>& set) {
  Problem sub(problem.num_variables());
  sub.SetObjective(problem.objective());
  for (const LinearBlock& block : problem.linear_blocks())
    sub.AddLinear(block.name, block.G, block.h);
  const auto& blocks = problem.cone_blocks();
  size_t k = 0;
  std::vector<int> rows;
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    rows.clear();
    for (; k < set.size() && set[k].block == b; ++k) rows.push_back(set[k].row);
    if (rows.empty()) continue;
    const ConeBlock& block = blocks[b];
    sub.AddCones(block.name, block.a(rows), block.A(rows, Eigen::all), block.b(rows),
                 block.g(rows, Eigen::all));
  }
  return sub;
}

}  // namespace

void SolveNativeOnWorkingSet(const Options& options, const Problem& problem, Solution* solution,
                             Summary* summary) {
  const int n = problem.num_variables();
  const auto& blocks = problem.cone_blocks();
  const int m = problem.num_cones();
  // Where each block's cones start in the flat numbering, and the flat list of all cones.
  std::vector<int> first(blocks.size() + 1, 0);
  for (size_t b = 0; b < blocks.size(); ++b) first[b + 1] = first[b] + blocks[b].size();
  std::vector<ConeRef> all(m);
  for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
    for (int j = 0; j < blocks[b].size(); ++j) all[first[b] + j] = {b, j};
  }

  // W starts as an even spread of the cones (they are usually ordered along a frequency grid).
  std::vector<char> in_set(m, 0);
  const int initial = std::min(m, std::max(options.working_set_initial_cones, 2 * n));
  for (int k = 0; k < initial; ++k) in_set[static_cast<int64_t>(k) * m / initial] = 1;
  const int per_round = std::max(options.working_set_cones_per_round, 2 * n);

  std::vector<ConeRef> set;
  Eigen::VectorXd violation(m);
  Summary round_summary;
  std::string log;
  int total_iterations = 0;
  double solve_time = 0.0, setup_time = 0.0;
  // The summary of the last solve, made the whole problem's: its description (backend, sizes, the
  // validation time already in setup_time_s) kept, iterations and times summed over every solve.
  const auto Adopt = [&](Summary last, int cones_used, const std::string& note) {
    last.backend = summary->backend;
    last.num_variables = summary->num_variables;
    last.num_linear = summary->num_linear;
    last.num_cones = summary->num_cones;
    last.working_set_rounds = summary->working_set_rounds;
    last.working_set_cones = cones_used;
    last.iterations = total_iterations;
    last.setup_time_s = summary->setup_time_s + setup_time;
    last.solve_time_s = solve_time;
    last.full_log = log + last.full_log;
    last.message += note;
    *summary = std::move(last);
  };
  const auto solve_full = [&](const std::string& why) {
    Summary full;
    SolveNative(options, problem, solution, &full);
    total_iterations += full.iterations;
    setup_time += full.setup_time_s;
    solve_time += full.solve_time_s;
    Adopt(std::move(full), m, " (working set: " + why + "; solved on all cones)");
  };

  // The relaxation's solution as the whole problem's: zero multipliers on the cones left out.
  const auto TakeRelaxation = [&](const Solution& sub_solution) {
    *solution = Solution();
    solution->x = sub_solution.x;
    solution->objective = sub_solution.objective;
    solution->z_linear = sub_solution.z_linear;
    solution->z_cones = Eigen::MatrixXd::Zero(m, 3);
    for (size_t k = 0; k < set.size(); ++k) {
      solution->z_cones.row(first[set[k].block] + set[k].row) = sub_solution.z_cones.row(k);
    }
  };

  for (int round = 1;; ++round) {
    set.clear();
    for (int k = 0; k < m; ++k) {
      if (in_set[k]) set.push_back(all[k]);
    }
    if (2 * set.size() > static_cast<size_t>(m)) {
      solve_full("more than half the cones were needed");
      return;
    }
    const auto build_start = std::chrono::steady_clock::now();
    const Problem sub = Restrict(problem, set);
    setup_time +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
    Solution sub_solution;
    round_summary = Summary();
    SolveNative(options, sub, &sub_solution, &round_summary);
    total_iterations += round_summary.iterations;
    setup_time += round_summary.setup_time_s;
    solve_time += round_summary.solve_time_s;
    summary->working_set_rounds = round;
    log += Format("working set round %d: %d of %d cones, %s, %d iterations\n", round,
                  static_cast<int>(set.size()), m, TerminationName(round_summary.termination),
                  round_summary.iterations);
    if (round_summary.termination == Termination::kInfeasible) {
      // The relaxation's certificate is one for all cones.
      TakeRelaxation(sub_solution);
      break;
    }
    if (round_summary.termination != Termination::kConverged) {
      solve_full(std::string("round ") + std::to_string(round) + " ended " +
                 TerminationName(round_summary.termination));
      return;
    }
    // Every cone at the relaxation's answer: violation relative to the cone's own scale.
    const Eigen::VectorXd& x = sub_solution.x;
    for (int b = 0; b < static_cast<int>(blocks.size()); ++b) {
      const ConeBlock& block = blocks[b];
      const Eigen::VectorXd t = block.b + block.g * x;
      const Eigen::VectorXd u = (block.a + block.A * x.cast<std::complex<double>>()).cwiseAbs();
      violation.segment(first[b], block.size()) =
          (u - t).array() / (1.0 + t.array().abs().max(u.array()));
    }
    std::vector<int> violated;
    for (int k = 0; k < m; ++k) {
      if (!in_set[k] && violation[k] > options.feasibility_tolerance) violated.push_back(k);
    }
    if (violated.empty()) {
      TakeRelaxation(sub_solution);
      break;
    }
    const size_t take = std::min(violated.size(), static_cast<size_t>(per_round));
    std::partial_sort(violated.begin(), violated.begin() + take, violated.end(),
                      [&](int i, int j) { return violation[i] > violation[j]; });
    for (size_t k = 0; k < take; ++k) in_set[violated[k]] = 1;
  }

  if (!options.log_iterations) round_summary.full_log.clear();
  Adopt(std::move(round_summary), static_cast<int>(set.size()),
        Format(" (working set: %d of %d cones after %d rounds)", static_cast<int>(set.size()), m,
               summary->working_set_rounds));
}

}  // namespace servotune::conic::internal
