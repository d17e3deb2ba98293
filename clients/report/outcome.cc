#include "outcome.h"

#include <cmath>

#include "figures.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

std::string Change(const v1::Metric& m) {
  if (!std::isfinite(m.before()) || !std::isfinite(m.after())) return "-";
  if (m.unit() == "dB" || m.unit() == "deg")
    return Format("%+.3g %s", m.after() - m.before(), m.unit().c_str());
  return Percent(m.after(), m.before());
}

// Whether the change goes the metric's better way ("" when it has none).
std::string Verdict(const v1::Metric& m) {
  if (!std::isfinite(m.before()) || !std::isfinite(m.after()) ||
      m.better() == v1::Metric::BETTER_UNSPECIFIED || m.after() == m.before())
    return "";
  const bool lower = m.after() < m.before();
  return lower == (m.better() == v1::Metric::LOWER) ? "better" : "worse";
}

}  // namespace

std::optional<v1::DesignOutcome> FindOutcome(const google::protobuf::Message& result) {
  auto outcome = ReadOutcome(result.SerializeAsString());
  return outcome.ok() ? *outcome : std::nullopt;
}

std::string SolverLine(const v1::SolverSummary& s) {
  if (s.solver().empty() && s.termination().empty()) return "";
  std::string line = "Solver: " + (s.solver().empty() ? std::string("?") : s.solver());
  if (!s.termination().empty()) line += ", " + s.termination();
  if (s.iterations() > 0) line += Format(", %d iterations", s.iterations());
  const double t = s.setup_time_s() + s.solve_time_s();
  if (t > 0) line += Format(", %.3g s", t);
  if (!s.message().empty()) line += " (" + s.message() + ")";
  return line;
}

OutcomeView ViewOutcome(const google::protobuf::Message& result) {
  OutcomeView view;
  const std::optional<v1::DesignOutcome> outcome = FindOutcome(result);
  if (!outcome) return view;
  view.present = true;
  view.feasible = outcome->feasible();
  view.explanation = outcome->explanation();
  view.report = outcome->report();
  if (outcome->has_solver()) view.solver = SolverLine(outcome->solver());
  view.metrics.title = "Headline figures, before and after the design";
  view.metrics.header = {"figure", "of", "before", "after", "unit", "change", ""};
  for (const v1::Metric& m : outcome->metrics()) {
    view.metrics.rows.push_back({m.name(), m.scope().empty() ? "design" : m.scope(),
                                 Num(m.before()), Num(m.after()), m.unit(), Change(m), Verdict(m)});
  }
  return view;
}

}  // namespace servotune::report
