// The peak_filter result (result.h).
#include "result.h"

#include <cmath>
#include <limits>
#include <string>

#include "explanation.h"
#include "peak_filter.h"
#include "servotune/sdk/decibel.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/solver_summary_proto.h"

namespace servotune::peak_filter {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void ToProto(const FamilyMargin& m, v1::ConstraintCheck* proto) {
  proto->set_constraint(m.name);
  proto->set_worst_margin(m.margin);
  proto->set_frequency_hz(m.freq_hz);
  if (m.margin < 0) proto->set_relax(Relax(m.name));
}

// Margins of the SISO loop L of one axis, with the Gershgorin clearance over the band (where
// interaction > 0).
Status LoopMarginsProto(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop,
                        const Eigen::ArrayXd& band_interaction, const mimo::MarginCircle& circle,
                        v1::PeakFilterMargins* proto) {
  StatusOr<mimo::LoopMargins> margins = mimo::SisoMargins(freq_hz, loop);
  if (!margins.ok()) return margins.status();
  mimo::ToProto(*margins, proto->mutable_siso());
  proto->set_upper_gain_margin_db(margins->upper_gain_margin_db);
  proto->set_upper_phase_crossover_hz(margins->upper_phase_crossover_hz);
  proto->set_lower_gain_margin_db(margins->lower_gain_margin_db);
  proto->set_lower_phase_crossover_hz(margins->lower_phase_crossover_hz);
  proto->set_conditionally_stable(std::isfinite(margins->lower_gain_margin_db));
  StatusOr<mimo::GridMinimum> circle_distance = mimo::CircleDistance(freq_hz, loop, circle);
  if (!circle_distance.ok()) return circle_distance.status();
  proto->mutable_siso()->set_circle_distance(circle_distance->value);
  proto->set_circle_distance_hz(circle_distance->freq_hz);
  std::vector<int> band;
  for (int k = 0; k < band_interaction.size(); ++k)
    if (band_interaction[k] > 0) band.push_back(k);
  proto->set_gershgorin_clearance(kInf);
  if (!band.empty()) {
    const int m = static_cast<int>(band.size());
    Eigen::ArrayXd f(m);
    Eigen::ArrayXXcd diagonal(m, 1);
    Eigen::ArrayXXd radius(m, 1);
    for (int i = 0; i < m; ++i) {
      f[i] = freq_hz[band[i]];
      diagonal(i, 0) = loop[band[i]];
      radius(i, 0) = band_interaction[band[i]] * std::abs(loop[band[i]]);  // (7.17)
    }
    StatusOr<mimo::GridMinimum> clearance = mimo::GershgorinClearance(f, diagonal, radius);
    if (!clearance.ok()) return clearance.status();
    proto->set_gershgorin_clearance(clearance->value);
    proto->set_gershgorin_clearance_hz(clearance->freq_hz);
  }
  return Status::Ok();
}

// The axis before its design: where its filter goes, its band, its margins without the filter and
// the checks at the initial filter.
Status AxisSetupToProto(const StageData& stage, const Settings& cfg,
                        const mimo::MarginCircle& circle, const AxisWork& w,
                        v1::PeakFilterAxis* out) {
  const int l = w.axis;
  out->set_axis(static_cast<uint32_t>(l));
  out->set_name(stage.AxisName(l));
  out->set_frequency_hz(w.frequency_hz);
  out->set_crossover_hz(w.crossover_hz);
  out->set_gershgorin_band_lower_hz(cfg.band_lower * w.crossover_hz);
  out->set_gershgorin_band_upper_hz(cfg.band_upper * w.crossover_hz);
  out->set_max_interaction_index(w.problem.interaction.maxCoeff());
  if (Status s = LoopMarginsProto(stage.freq_hz(), w.problem.loop, w.problem.interaction, circle,
                                  out->mutable_before());
      !s.ok()) {
    return s;
  }
  for (const FamilyMargin& m : w.initial_checks) ToProto(m, out->add_initial_checks());
  out->set_alpha_initial_filter(w.alpha_initial_filter);
  return Status::Ok();
}

// The bisection of a designed axis (one whose loop crosses 1): its summary and its steps.
void BisectionToProto(const v1::PeakFilterRequest& request, const Settings& cfg,
                      const AxisDesign& ad, v1::PeakFilterAxis* out) {
  v1::SolverSummary* solver = out->mutable_solver();
  ccp::ToProto(ad.bisection_summary, cfg.backend, ad.solver_iterations, ad.solver_time_s, solver);
  if (request.omit_log()) solver->clear_full_report();
  for (const BisectionRecord& r : ad.bisection) {
    v1::BisectionLog* b = out->add_bisection();
    b->set_step(r.step.step);
    b->set_alpha(r.step.alpha);
    b->set_feasible(r.step.feasible);
    b->set_alpha_ok(r.step.alpha_ok);
    b->set_alpha_ng(r.step.alpha_ng);
    b->set_slack(r.slack);
    b->set_rho(r.rho);
    b->set_eta(r.eta);
    b->set_ccp_iterations(r.ccp_iterations);
    b->set_solver_iterations(r.solver_iterations);
    b->set_time_s(r.step.time_s);
    if (!request.omit_log()) b->set_ccp_report(r.ccp_report);
  }
}

// The design of one axis into its proto, with everything judged with every filter in place:
// its margins with F, |S_ll| at the peak and the RMS from the MIMO closed loops.
Status AxisToProto(const v1::PeakFilterRequest& request, const StageData& stage,
                   const Settings& cfg, const mimo::MarginCircle& circle, const AxisWork& w,
                   const WithFilters& with, v1::PeakFilterAxis* out) {
  if (Status s = AxisSetupToProto(stage, cfg, circle, w, out); !s.ok()) return s;
  const AxisDesign& ad = w.design;
  const int l = w.axis;
  const bool feasible = w.feasible();
  out->set_feasible(feasible);
  out->set_rho(ad.rho);
  out->set_eta(ad.eta);
  out->set_alpha(ad.alpha);
  out->set_alpha_infeasible(ad.alpha_infeasible);
  out->set_peak_gain_db(ad.eta > 0 ? Db(ad.rho / ad.eta) : kInf);
  out->set_time_s(ad.time_s);
  out->set_sensitivity_at_peak_db_before(Db(std::abs(stage.sensitivity.entry(l, l)[w.peak_index])));
  out->set_sensitivity_at_peak_db_after(Db(std::abs(with.sensitivity.entry(l, l)[w.peak_index])));
  out->set_explanation(w.explanation);
  if (w.crossover_hz > 0) BisectionToProto(request, cfg, ad, out);
  out->set_rms_error_before(SpectrumRms(stage.freq_hz(), Column(stage.error, l)));
  out->set_rms_error_after(SpectrumRms(stage.freq_hz(), Column(with.predicted_error, l)));
  if (!feasible) {
    *out->mutable_after() = out->before();
    return Status::Ok();
  }
  StatusOr<AxisConstraints> constraints = AxisConstraints::Build(w.problem);
  if (!constraints.ok()) return constraints.status();
  for (const FamilyMargin& m : constraints->Margins(ad.rho, ad.eta, ad.alpha))
    ToProto(m, out->add_final_checks());
  if (Status s = LoopMarginsProto(stage.freq_hz(), w.problem.loop * with.filter[l],
                                  w.problem.interaction, circle, out->mutable_after());
      !s.ok()) {
    return s;
  }
  StatusOr<v1::Filter> proto = lti::ToFilterProto(lti::PeakFilter{w.frequency_hz, ad.rho, ad.eta},
                                                  stage.freq_hz(), cfg.sample_time_s);
  if (!proto.ok()) return proto.status();
  *out->mutable_filter() = std::move(*proto);
  out->mutable_filter()->mutable_frf()->set_name(out->name() + " peak filter");
  return Status::Ok();
}

// The report's lines of one axis.
std::string AxisReport(const v1::PeakFilterAxis& a) {
  std::string r = Format("  %-8s f %.4g Hz: ", a.name().c_str(), a.frequency_hz());
  if (!a.feasible()) return r + "INFEASIBLE: " + a.explanation() + "\n";
  if (std::isinf(a.alpha_infeasible())) {
    r += Format("alpha at alpha_max %.5g (the bisection never failed): raise alpha_max; ",
                a.alpha());
  }
  r += Format(
      "rho %.5g, eta %.5g (peak %+.1f dB), alpha %.5g (initial filter %.5g), |S_ll| at f %.1f "
      "-> %.1f dB, RMS %.4g -> %.4g (%+.1f %%), %.1f ms\n",
      a.rho(), a.eta(), a.peak_gain_db(), a.alpha(), a.alpha_initial_filter(),
      a.sensitivity_at_peak_db_before(), a.sensitivity_at_peak_db_after(), a.rms_error_before(),
      a.rms_error_after(), 100 * (a.rms_error_after() / a.rms_error_before() - 1),
      1e3 * a.time_s());
  r += Format(
      "           margins before -> after: GM upper %.2f -> %.2f dB, lower %.2f -> %.2f dB, PM "
      "%.1f -> %.1f deg, modulus %.3f -> %.3f, circle %.4f -> %.4f, Gershgorin %.4f -> %.4f\n",
      a.before().upper_gain_margin_db(), a.after().upper_gain_margin_db(),
      a.before().lower_gain_margin_db(), a.after().lower_gain_margin_db(),
      a.before().siso().phase_margin_deg(), a.after().siso().phase_margin_deg(),
      a.before().siso().modulus_margin(), a.after().siso().modulus_margin(),
      a.before().siso().circle_distance(), a.after().siso().circle_distance(),
      a.before().gershgorin_clearance(), a.after().gershgorin_clearance());
  if (a.after().conditionally_stable()) {
    // A -180 deg crossing where |L| > 1 (the integrator and the boost below f_c, the peak
    // filter's phase lag above its frequency): the loop is stable only above a gain.
    r += Format(
        "           conditionally stable: a gain reduction of %.2f dB destabilises the loop (-180 "
        "deg at %.4g Hz with |L| > 1; ",
        a.after().lower_gain_margin_db(), a.after().lower_phase_crossover_hz());
    r += a.before().conditionally_stable()
             ? Format("%.2f dB at %.4g Hz without the filter)\n", a.before().lower_gain_margin_db(),
                      a.before().lower_phase_crossover_hz())
             : std::string("made by the filter, not conditionally stable without it)\n");
  }
  std::string failing;
  for (const v1::ConstraintCheck& c : a.initial_checks()) {
    if (c.worst_margin() < 0) {
      failing += Format("%s%s at %.4g Hz (%.3g %%)", failing.empty() ? "" : ", ",
                        c.constraint().c_str(), c.frequency_hz(), 100 * c.worst_margin());
    }
  }
  if (!failing.empty()) {
    r += "           the initial filter was infeasible (" + failing +
         "); the CCP's phase one started from it\n";
  }
  return r;
}

std::string ReportHeader(const StageData& stage, const Settings& cfg,
                         const mimo::MarginCircle& circle, int axes) {
  const Eigen::ArrayXd& f = stage.freq_hz();
  const int K = stage.points();
  return Format(
      "peak_filter (M ch. 7): %d axis design%s, %d grid points %.4g-%.4g Hz, circle g_m %.3g dB "
      "/ Phi_m %.3g deg (sigma %.4f, r_m %.4f), beta %g, solver %s\n",
      axes, axes == 1 ? "" : "s", K, f[0], f[K - 1], cfg.gain_margin_db, cfg.phase_margin_deg,
      circle.sigma, circle.radius, cfg.beta, conic::BackendName(cfg.backend));
}

// The headline figures: the error RMS of every plant axis (7.29), |S_ll| at the filter frequency
// and the modulus margin of every designed axis, and the loci distance of the MIMO loop.
void AddMetrics(const StageData& stage, const v1::PeakFilterResult& result,
                v1::DesignOutcome* outcome) {
  for (int l = 0; l < stage.n(); ++l) {
    AddMetric(outcome, "error_rms", "axis unit", result.rms_error_before(l),
              result.rms_error_after(l), v1::Metric::LOWER, stage.AxisName(l));
  }
  for (const v1::PeakFilterAxis& a : result.axes()) {
    AddMetric(outcome, "sensitivity_at_peak", "dB", a.sensitivity_at_peak_db_before(),
              a.sensitivity_at_peak_db_after(), v1::Metric::LOWER, a.name());
    AddMetric(outcome, "modulus_margin", "", a.before().siso().modulus_margin(),
              a.after().siso().modulus_margin(), v1::Metric::HIGHER, a.name());
  }
  AddMetric(outcome, "loci_distance", "", result.loci_distance_before(),
            result.loci_distance_after(), v1::Metric::HIGHER);
}

}  // namespace

Status AssembleResult(const v1::PeakFilterRequest& request, const StageData& stage,
                      const Settings& cfg, const mimo::MarginCircle& circle,
                      const std::vector<AxisWork>& work, const WithFilters& with,
                      Clock::time_point start, v1::PeakFilterResult* result) {
  const Eigen::ArrayXd& f = stage.freq_hz();
  frf::Frf predicted = with.predicted_error;
  predicted.name = "predicted error spectrum e_w = S_w S^-1 e (7.29)";
  frf::ToProto(predicted, result->mutable_predicted_error_spectrum());
  for (int k = 0; k < stage.points(); ++k) result->add_interaction_index(stage.interaction[k]);
  for (int l = 0; l < stage.n(); ++l) {
    result->add_rms_error_before(SpectrumRms(f, Column(stage.error, l)));
    result->add_rms_error_after(SpectrumRms(f, Column(with.predicted_error, l)));
  }
  result->set_circle_sigma(circle.sigma);
  result->set_circle_radius(circle.radius);
  result->set_loci_distance_before(with.loci_before.value);
  result->set_loci_distance_after(with.loci_after.value);
  result->set_loci_distance_after_hz(with.loci_after.freq_hz);

  v1::DesignOutcome* outcome = result->mutable_outcome();
  bool all_feasible = true;
  std::string explanation;
  std::string report = ReportHeader(stage, cfg, circle, static_cast<int>(work.size()));
  for (const AxisWork& w : work) {
    v1::PeakFilterAxis* out = result->add_axes();
    if (Status s = AxisToProto(request, stage, cfg, circle, w, with, out); !s.ok()) return s;
    all_feasible = all_feasible && out->feasible();
    if (!w.explanation.empty()) explanation += (explanation.empty() ? "" : "\n") + w.explanation;
    AddSolves(out->solver(), outcome->mutable_solver());
    report += AxisReport(*out);
  }
  report += Format(
      "  MIMO characteristic loci, min |1 + lambda_i(P C F)|: %.4f without, %.4f with the "
      "filters (at %.4g Hz)\n",
      with.loci_before.value, with.loci_after.value, with.loci_after.freq_hz);
  if (!request.omit_log()) {
    for (const AxisWork& w : work) {
      if (w.crossover_hz > 0) {  // DesignAxis ran
        report += "  bisection, " + stage.AxisName(w.axis) + ":\n" +
                  w.design.bisection_summary.FullReport();
      }
    }
  }
  outcome->set_feasible(all_feasible);
  outcome->set_explanation(explanation);
  result->set_total_time_s(Seconds(start));
  report += Format("  total %.1f ms\n", 1e3 * result->total_time_s());
  outcome->set_report(report);
  AddMetrics(stage, *result, outcome);
  return Status::Ok();
}

}  // namespace servotune::peak_filter
