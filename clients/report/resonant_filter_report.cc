// The resonant_filter page (M ch. 6, DESIGN.md §3.2): per plant case the error |S d| before and
// after the filters (6.4a), the PZT stroke against its limit (6.12-6.13), |1 + L| against its
// bound (6.4c), and the Bode plots of F_p and F_v. The spectra come from the result when it
// carries them (omit_spectra unset) and are otherwise computed from the request's plant cases with
// the result's filters; |1 + L| always needs the request.
#include <cmath>
#include <set>

#include "builders.h"
#include "figures.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

struct CaseLoops {
  Eigen::ArrayXcd gp, gv, d;  // G_p, G_v, d on the grid
};

// A 1 x 1 FRF of a case, whose grid may be left empty (then it is the request's).
StatusOr<Eigen::ArrayXcd> CaseEntry(const v1::FrequencyResponse& proto,
                                    const v1::ResonantFilterRequest& request,
                                    const std::string& field) {
  v1::FrequencyResponse copy = proto;
  if (copy.freq_hz_size() == 0) *copy.mutable_freq_hz() = request.freq_hz();
  StatusOr<frf::Frf> frf = frf::FromProto(copy);
  if (!frf.ok()) return frf.status().WithFieldPrefix(field);
  if (frf->outputs != 1 || frf->inputs != 1) return InvalidArgument(field, "is not 1 x 1");
  return Eigen::ArrayXcd(frf->entry(0, 0));
}

StatusOr<std::vector<CaseLoops>> ReadCases(const v1::ResonantFilterRequest& request,
                                           const v1::ResonantFilterResult& result) {
  if (request.freq_hz_size() != result.freq_hz_size()) {
    return InvalidArgument("--request.freq_hz",
                           Format("has %d points; the result has %d (is it this result's "
                                  "request?)",
                                  request.freq_hz_size(), result.freq_hz_size()));
  }
  if (request.cases_size() != result.cases_size()) {
    return InvalidArgument("--request.cases", Format("%d cases; the result has %d",
                                                     request.cases_size(), result.cases_size()));
  }
  std::vector<CaseLoops> cases;
  for (int c = 0; c < request.cases_size(); ++c) {
    const std::string field = Format("--request.cases[%d]", c);
    const v1::ResonantFilterCase& rc = request.cases(c);
    CaseLoops loops;
    for (const auto& [proto, name, out] :
         {std::tuple{&rc.g_pzt(), "g_pzt", &loops.gp}, std::tuple{&rc.g_vcm(), "g_vcm", &loops.gv},
          std::tuple{&rc.disturbance(), "disturbance", &loops.d}}) {
      StatusOr<Eigen::ArrayXcd> entry = CaseEntry(*proto, request, field + "." + name);
      if (!entry.ok()) return entry.status();
      *out = std::move(*entry);
    }
    cases.push_back(std::move(loops));
  }
  return cases;
}

std::vector<double> Repeated(const google::protobuf::RepeatedField<double>& r) {
  return {r.begin(), r.end()};
}

Table CasesTable(const v1::ResonantFilterResult& result) {
  Table t;
  t.title = "Per plant case: worst and RMS error |S d|, PZT stroke, modulus margin |1 + L|";
  t.header = {"case",       "worst e before [nm]", "after [nm]",
              "change",     "RMS e before [nm]",   "after [nm]",
              "change",     "stroke before [nm]",  "after [nm]",
              "limit [nm]", "min |1+G|",           "min |1+L|",
              "bound",      "max phase dev. [deg]"};
  for (const v1::ResonantCaseResult& c : result.cases()) {
    t.rows.push_back(
        {c.name(), Num(1e9 * c.worst_error_before_m()), Num(1e9 * c.worst_error_after_m()),
         Percent(c.worst_error_after_m(), c.worst_error_before_m()),
         Num(1e9 * c.rms_error_before_m()), Num(1e9 * c.rms_error_after_m()),
         Percent(c.rms_error_after_m(), c.rms_error_before_m()), Num(1e9 * c.stroke_before_m()),
         Num(1e9 * c.stroke_after_m()), Num(1e9 * c.stroke_limit_m()),
         Num(c.modulus_margin_before(), "%.3g"), Num(c.modulus_margin_after(), "%.3g"),
         Num(c.modulus_margin_bound(), "%.3g"), Num(c.max_phase_deviation_deg(), "%.3g")});
  }
  t.note = Format(
      "Sequential convexification: %s after %d iterations; %d grid points (cases x "
      "frequencies); %.3g s.",
      result.outcome().solver().termination().c_str(), result.ccp_iterations(),
      result.grid_points(), result.design_time_s());
  return t;
}

Table TermsTable(const v1::ResonantFilterResult& result) {
  Table t;
  t.title = "Filter terms (rho_1 2 zeta w s + rho_2 w^2) / (s^2 + 2 zeta w s + w^2); F = 1 + sum";
  t.header = {"actuator", "f [Hz]", "zeta", "rho1", "rho2"};
  for (const v1::ResonantActuatorFilter& a : result.filters()) {
    for (const v1::ResonantTermResult& term : a.terms()) {
      t.rows.push_back({a.actuator(), Num(term.frequency_hz()), Num(term.zeta(), "%.3g"),
                        Num(term.rho1()), Num(term.rho2())});
    }
  }
  return t;
}

}  // namespace

Status BuildResonantFilterPage(const v1::ResonantFilterResult& result,
                               const v1::ResonantFilterRequest* request, Page* page) {
  page->title =
      Format("Resonant filters: %d plant case%s, %d filter frequencies", result.cases_size(),
             result.cases_size() == 1 ? "" : "s", result.filter_frequencies_hz_size());
  const Eigen::ArrayXd grid =
      Eigen::Map<const Eigen::ArrayXd>(result.freq_hz().data(), result.freq_hz_size());
  const std::vector<double> f = Values(grid);
  const int K = static_cast<int>(grid.size());

  // F_p and F_v as implemented (discrete, on the grid).
  Eigen::ArrayXcd fp = Eigen::ArrayXcd::Ones(K), fv = Eigen::ArrayXcd::Ones(K);
  Figure bode = BodeFigure("filters-bode", "F_p (PZT) and F_v (VCM), as implemented");
  for (const v1::ResonantActuatorFilter& a : result.filters()) {
    StatusOr<frf::Frf> frf = frf::FromProto(a.filter().frf());
    if (!frf.ok()) return frf.status().WithFieldPrefix("result.filters." + a.actuator());
    if (frf->points() != K) return InvalidArgument("result.filters", "not on the result's grid");
    (a.actuator() == "pzt" ? fp : fv) = frf->entry(0, 0);
    AddBode(&bode, "F_" + std::string(a.actuator() == "pzt" ? "p" : "v"), grid, frf->entry(0, 0));
  }
  std::vector<CaseLoops> cases;
  if (request != nullptr) {
    StatusOr<std::vector<CaseLoops>> read = ReadCases(*request, result);
    if (!read.ok()) return read.status();
    cases = std::move(*read);
  }

  Figure error =
      SpectrumFigure("error", "|S d| per case, before and after the filters (6.4a)", "|e| [m]");
  Figure stroke = SpectrumFigure("stroke",
                                 "PZT stroke |L_p d / (1 + L)| per case against its limit y_p,max "
                                 "(6.12-6.13)",
                                 "|y_p| [m]");
  Figure modulus =
      SpectrumFigure("modulus", "|1 + L| per case against its bound 1/|w_s| (6.4c)", "|1 + L| [-]");
  bool spectra_from_request = false;
  std::set<double> bounds;
  for (int c = 0; c < result.cases_size(); ++c) {
    const v1::ResonantCaseResult& rc = result.cases(c);
    const std::string group = rc.name().empty() ? Format("case %d", c + 1) : rc.name();
    // Before: the case's colour, lighter (solid: dashes on spiky 25 000-point spectra make
    // panning slow); after: full colour.
    auto add = [&](Figure* fig, const std::string& what, std::vector<double> y, bool before) {
      Series s = Line(group + " " + what, f, std::move(y), "");
      s.group = group;
      s.width = before ? 1.0 : 1.4;
      s.opacity = before ? 0.35 : 1.0;
      fig->series.push_back(std::move(s));
    };
    std::optional<Eigen::ArrayXcd> w_given, w;
    if (!cases.empty()) {
      const CaseLoops& lc = cases[c];
      w_given = 1.0 + lc.gp + lc.gv;
      w = 1.0 + lc.gp * fp + lc.gv * fv;
    }
    const bool has_spectra = rc.error_before_m_size() == K && rc.error_after_m_size() == K;
    if (has_spectra) {
      add(&error, "before", Repeated(rc.error_before_m()), true);
      add(&error, "after", Repeated(rc.error_after_m()), false);
    } else if (w) {
      spectra_from_request = true;
      add(&error, "before", Values(cases[c].d.abs() / w_given->abs()), true);
      add(&error, "after", Values(cases[c].d.abs() / w->abs()), false);
    }
    if (w) add(&stroke, "before", Values((cases[c].gp * cases[c].d).abs() / w_given->abs()), true);
    if (rc.stroke_after_spectrum_m_size() == K) {
      add(&stroke, "after", Repeated(rc.stroke_after_spectrum_m()), false);
    } else if (w) {
      spectra_from_request = true;
      add(&stroke, "after", Values((cases[c].gp * fp * cases[c].d).abs() / w->abs()), false);
    }
    if (w) {
      add(&modulus, "before |1 + G|", Values(w_given->abs()), true);
      add(&modulus, "after |1 + L|", Values(w->abs()), false);
    }
    bounds.insert(rc.modulus_margin_bound());
  }
  for (double hz : result.filter_frequencies_hz()) {
    error.lines.push_back({true, hz, "", "#bbb", 0});
  }
  error.notes.push_back(
      "Dotted: with the given controllers; solid: with F_p and F_v. Vertical "
      "lines: the filter frequencies.");
  stroke.lines.push_back({false, result.stroke_limit_m(), "y_p,max", "#d62728", 0});
  for (double b : bounds)
    modulus.lines.push_back({false, b, Format("bound %.3g", b), "#d62728", 0});
  const bool any_spectra = !error.series.empty();
  if (!any_spectra) {
    error.missing = NeedsRequest(
        "the error spectra (the result was made with omit_spectra) or "
        "the plant cases");
  }
  if (stroke.series.empty()) stroke.missing = error.missing;
  if (cases.empty()) {
    modulus.missing = NeedsRequest("the plant cases G_p, G_v");
    if (!stroke.series.empty())
      stroke.notes.push_back("The stroke before the filters needs the request (--request).");
  }
  if (spectra_from_request) {
    error.notes.push_back(
        "The result carries no spectra (omit_spectra): computed from the "
        "request's cases with the result's filters.");
  }
  page->sections.push_back(Section{"Design", "", {CasesTable(result), TermsTable(result)}, {}});
  page->sections.push_back(
      Section{"Per plant case", "", {}, {std::move(error), std::move(stroke), std::move(modulus)}});
  page->sections.push_back(Section{"Filters", "", {}, {std::move(bode)}});
  return Status::Ok();
}

}  // namespace servotune::report
