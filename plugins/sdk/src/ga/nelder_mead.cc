// The Nelder-Mead simplex of nelder_mead.h (Lagarias, Reeds, Wright, Wright 1998, Algorithm 1).
#include "servotune/sdk/ga/nelder_mead.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "core/report_text.h"

namespace servotune::ga {

using internal::Format;

const char* TerminationName(NelderMeadTermination t) {
  switch (t) {
    case NelderMeadTermination::kConverged:
      return "converged";
    case NelderMeadTermination::kEvaluationLimit:
      return "evaluation_limit";
    case NelderMeadTermination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

bool NelderMeadOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (max_evaluations < 1)
    return fail(Format("max_evaluations: %d is less than 1", max_evaluations));
  if (!(initial_step > 0.0 && std::isfinite(initial_step))) {
    return fail(Format("initial_step: %g is not a finite value > 0", initial_step));
  }
  if (!(x_tolerance >= 0.0)) return fail(Format("x_tolerance: %g is negative", x_tolerance));
  if (!(cost_tolerance >= 0.0))
    return fail(Format("cost_tolerance: %g is negative", cost_tolerance));
  return true;
}

void NelderMead(const NelderMeadOptions& options, const CostFunction& cost,
                const Eigen::VectorXd& x0, const Eigen::VectorXd& lower,
                const Eigen::VectorXd& upper, NelderMeadSummary* summary) {
  const auto start = internal::Clock::now();
  *summary = NelderMeadSummary{};
  std::string error;
  if (!options.IsValid(&error)) {
    summary->message = "options." + error;
    return;
  }
  const int n = static_cast<int>(x0.size());
  const bool boxed = lower.size() > 0 || upper.size() > 0;
  if (n < 1 || !x0.allFinite()) {
    summary->message = "x0: empty or not finite";
    return;
  }
  if (boxed && (lower.size() != n || upper.size() != n || (lower.array() > upper.array()).any())) {
    summary->message = Format("bounds: need %d entries each with lower <= upper", n);
    return;
  }
  if (!cost) {
    summary->message = "cost: no cost function";
    return;
  }
  auto project = [&](Eigen::VectorXd* x) {
    if (boxed) *x = x->cwiseMax(lower).cwiseMin(upper);
  };
  auto f = [&](const Eigen::VectorXd& x) {
    ++summary->evaluations;
    const double c = cost(x);
    return std::isnan(c) ? std::numeric_limits<double>::infinity() : c;
  };

  // The initial simplex.
  std::vector<Eigen::VectorXd> vertex(n + 1, Eigen::VectorXd(n));
  std::vector<double> value(n + 1);
  vertex[0] = x0;
  project(&vertex[0]);
  value[0] = f(vertex[0]);
  summary->initial_cost = value[0];
  for (int j = 0; j < n; ++j) {
    vertex[j + 1] = vertex[0];
    double step = options.initial_step;
    if (boxed && vertex[0](j) + step > upper(j)) step = -step;
    vertex[j + 1](j) += step;
    project(&vertex[j + 1]);
    value[j + 1] = f(vertex[j + 1]);
  }

  std::vector<int> order(n + 1);
  Eigen::VectorXd centroid(n), reflected(n), trial(n);
  auto sort = [&]() {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return value[a] < value[b]; });
  };
  sort();
  summary->termination = NelderMeadTermination::kEvaluationLimit;
  while (summary->evaluations < options.max_evaluations) {
    const int best = order[0], worst = order[n], second_worst = order[n - 1];
    double extent = 0.0;
    for (int v = 0; v <= n; ++v) {
      extent = std::max(extent, (vertex[v] - vertex[best]).cwiseAbs().maxCoeff());
    }
    if (extent <= options.x_tolerance && value[worst] - value[best] <= options.cost_tolerance) {
      summary->termination = NelderMeadTermination::kConverged;
      break;
    }
    ++summary->iterations;
    centroid.setZero();
    for (int v = 0; v < n; ++v) centroid += vertex[order[v]];
    centroid /= n;

    reflected = centroid + (centroid - vertex[worst]);  // reflection, rho = 1
    project(&reflected);
    const double f_reflected = f(reflected);
    if (f_reflected < value[best]) {
      trial = centroid + 2.0 * (centroid - vertex[worst]);  // expansion, chi = 2
      project(&trial);
      const double f_expanded = f(trial);
      if (f_expanded < f_reflected) {
        vertex[worst] = trial;
        value[worst] = f_expanded;
      } else {
        vertex[worst] = reflected;
        value[worst] = f_reflected;
      }
    } else if (f_reflected < value[second_worst]) {
      vertex[worst] = reflected;
      value[worst] = f_reflected;
    } else {
      // Contraction (gamma = 1/2): outside when the reflection beat the worst, inside otherwise.
      const bool outside = f_reflected < value[worst];
      trial = outside ? Eigen::VectorXd(centroid + 0.5 * (reflected - centroid))
                      : Eigen::VectorXd(centroid + 0.5 * (vertex[worst] - centroid));
      project(&trial);
      const double f_contracted = f(trial);
      if (f_contracted < (outside ? f_reflected : value[worst])) {
        vertex[worst] = trial;
        value[worst] = f_contracted;
      } else {  // shrink towards the best (sigma = 1/2)
        for (int v = 0; v <= n; ++v) {
          if (v == best) continue;
          vertex[v] = vertex[best] + 0.5 * (vertex[v] - vertex[best]);
          value[v] = f(vertex[v]);
        }
      }
    }
    sort();
  }
  summary->x = vertex[order[0]];
  summary->cost = value[order[0]];
  summary->message = summary->termination == NelderMeadTermination::kConverged
                         ? "simplex extent and cost spread within tolerance"
                         : Format("%d evaluations spent", summary->evaluations);
  summary->solve_time_s = internal::Seconds(start);
}

std::string NelderMeadSummary::BriefReport() const {
  return Format("nelder-mead: %s, cost %.6g -> %.6g in %d iterations (%d evaluations), %.3g s",
                TerminationName(termination), initial_cost, cost, iterations, evaluations,
                solve_time_s);
}

std::string NelderMeadSummary::FullReport() const {
  std::string text = "Nelder-Mead simplex\n";
  text += Format("  termination   %s: %s\n", TerminationName(termination), message.c_str());
  text += Format("  cost          %.9g (start %.9g)\n", cost, initial_cost);
  text += Format("  iterations    %d\n  evaluations   %d\n  time          %.3g s\n", iterations,
                 evaluations, solve_time_s);
  return text;
}

}  // namespace servotune::ga
