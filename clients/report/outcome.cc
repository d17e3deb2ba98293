#include "outcome.h"

#include <cmath>

#include "figures.h"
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

const v1::DesignOutcome* FindOutcome(const google::protobuf::Message& result) {
  const auto* field = result.GetDescriptor()->FindFieldByName("outcome");
  if (field == nullptr || field->is_repeated() ||
      field->message_type() != v1::DesignOutcome::descriptor() ||
      !result.GetReflection()->HasField(result, field)) {
    return nullptr;
  }
  return static_cast<const v1::DesignOutcome*>(&result.GetReflection()->GetMessage(result, field));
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
  const v1::DesignOutcome* outcome = FindOutcome(result);
  if (outcome == nullptr) {
    // The text report of a result from before DesignOutcome, where it had one of its own.
    const auto* report = result.GetDescriptor()->FindFieldByName("report");
    if (report != nullptr && report->type() == google::protobuf::FieldDescriptor::TYPE_STRING &&
        !report->is_repeated())
      view.report = result.GetReflection()->GetString(result, report);
    return view;
  }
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
