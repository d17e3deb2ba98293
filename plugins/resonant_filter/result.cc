// The resonant_filter result (result.h).
#include "result.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "explanation.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/solver_summary_proto.h"

namespace servotune::resonant_filter {
namespace {

using Eigen::ArrayXd;
using Eigen::ArrayXXd;
using Eigen::Index;
using Eigen::VectorXd;

// The weights q_k of RMS^2 = sum_k q_k |x_k|^2 for a one-sided amplitude spectrum x (|x_k| = the
// amplitude A of the sinusoid in bin k, as the HDD benchmark's d = (2/N) DFT): q_k = n_k / 2 below
// Nyquist (a sinusoid's RMS is A / sqrt(2)), and q_K = 2 n_K at a point at Nyquist 1/(2 T_s)
// (that bin is scaled (1/N) DFT, so |x_K| = A with RMS A, and only half of it lies in the band:
// n_K = 1/2 on a grid of one point per bin gives |x_K|^2). n_k is the number of DFT bins of width
// B the point stands for: with B = 0 every point is one bin (n_k = 1, 1/2 at Nyquist); else its
// cell (meeting the neighbours' midway, the outer cells reaching B/2 beyond the first and last
// point, clipped at Nyquist) over B, the rectangle rule, which gives the same n_k on a grid with
// spacing B. The grid is above 0 Hz (ReadRequest), so there is no DC bin.
ArrayXd RmsWeights(const ArrayXd& freq_hz, double bin_hz, double nyquist_hz) {
  const Index K = freq_hz.size();
  ArrayXd bins = ArrayXd::Ones(K);
  const bool last_at_nyquist = std::abs(freq_hz[K - 1] - nyquist_hz) <= 1e-9 * nyquist_hz;
  if (bin_hz > 0) {
    ArrayXd lower(K), upper(K);
    lower[0] = std::max(0.0, freq_hz[0] - bin_hz / 2);
    lower.tail(K - 1) = (freq_hz.head(K - 1) + freq_hz.tail(K - 1)) / 2;
    upper.head(K - 1) = lower.tail(K - 1);
    upper[K - 1] = std::min(nyquist_hz, freq_hz[K - 1] + bin_hz / 2);
    bins = (upper - lower) / bin_hz;
  } else if (last_at_nyquist) {
    bins[K - 1] = 0.5;
  }
  ArrayXd weights = bins / 2;
  if (last_at_nyquist) weights[K - 1] = 2 * bins[K - 1];
  return weights;
}

double Rms(const ArrayXd& weights, const ArrayXd& amplitude) {
  return std::sqrt((weights * amplitude.square()).sum());
}

// F_p and F_v: their terms, and each as continuous parameters, biquad cascade at T_s and FRF.
Status FiltersToProto(const LoopData& data, const Settings& settings,
                      const lti::ResonantFilter& shape, const ResonantDesign& design,
                      const VectorXd& x, v1::ResonantFilterResult* result) {
  const char* actuator_names[2] = {"pzt", "vcm"};
  for (int a = 0; a < 2; ++a) {
    const VectorXd rho = design.Rho(x, a);
    lti::ResonantFilter filter = shape;
    v1::ResonantActuatorFilter* out = result->add_filters();
    out->set_actuator(actuator_names[a]);
    for (size_t i = 0; i < filter.terms.size(); ++i) {
      filter.terms[i].rho1 = rho[2 * static_cast<Index>(i)];
      filter.terms[i].rho2 = rho[2 * static_cast<Index>(i) + 1];
      v1::ResonantTermResult* t = out->add_terms();
      t->set_frequency_hz(filter.terms[i].frequency_hz);
      t->set_zeta(filter.terms[i].zeta);
      t->set_rho1(filter.terms[i].rho1);
      t->set_rho2(filter.terms[i].rho2);
    }
    StatusOr<v1::Filter> proto = lti::ToFilterProto(filter, data.freq_hz, settings.sample_time_s);
    if (!proto.ok())
      return proto.status().WithFieldPrefix(std::string("filters.") + actuator_names[a]);
    *out->mutable_filter() = std::move(*proto);
    out->mutable_filter()->mutable_discrete()->set_name(std::string("F_") + actuator_names[a]);
  }
  return Status::Ok();
}

// Per case the worst and RMS error, the stroke and the margins before and after, and (unless
// omit_spectra) the spectra.
void CasesToProto(const LoopData& data, const Settings& settings, const GivenLoops& given,
                  const Loops& loops, v1::ResonantFilterResult* result) {
  const ArrayXXd abs_w = loops.w.abs();
  const ArrayXXd error_after = data.d.abs() / abs_w;
  const ArrayXXd stroke_after = (loops.lp * data.d).abs() / abs_w;
  const ArrayXXd phase_deg = (loops.w / given.w).arg().abs() * (180.0 / std::numbers::pi);
  const ArrayXd rms_weights =
      RmsWeights(data.freq_hz, settings.spectrum_bin_hz, 0.5 / settings.sample_time_s);
  for (int c = 0; c < data.cases(); ++c) {
    v1::ResonantCaseResult* out = result->add_cases();
    out->set_name(data.names[c]);
    out->set_worst_error_before_m(given.error.col(c).maxCoeff());
    Index k_worst;
    out->set_worst_error_after_m(error_after.col(c).maxCoeff(&k_worst));
    out->set_worst_error_after_hz(data.freq_hz[k_worst]);
    out->set_rms_error_before_m(Rms(rms_weights, given.error.col(c)));
    out->set_rms_error_after_m(Rms(rms_weights, error_after.col(c)));
    out->set_stroke_before_m(given.stroke.col(c).maxCoeff());
    out->set_stroke_after_m(stroke_after.col(c).maxCoeff());
    out->set_stroke_limit_m(given.stroke_limit);
    out->set_modulus_margin_before(given.w.col(c).abs().minCoeff());
    out->set_modulus_margin_after(abs_w.col(c).minCoeff());
    out->set_modulus_margin_bound(given.modulus_bound[c]);
    out->set_max_phase_deviation_deg(phase_deg.col(c).maxCoeff());
    if (!settings.omit_spectra) {
      for (int k = 0; k < data.points(); ++k) {
        out->add_error_before_m(given.error(k, c));
        out->add_error_after_m(error_after(k, c));
        out->add_stroke_after_spectrum_m(stroke_after(k, c));
      }
    }
  }
  result->set_worst_error_before_m(given.error_scale);
  result->set_worst_error_after_m(error_after.maxCoeff());
  result->set_stroke_limit_m(given.stroke_limit);
}

void CcpLogToProto(const ResonantDesign& design, const ccp::Summary& summary, double error_scale,
                   v1::ResonantFilterResult* result) {
  result->set_ccp_iterations(summary.iterations);
  for (const ccp::IterationLog& e : summary.log) {
    v1::ResonantCcpIteration* it = result->add_ccp_log();
    it->set_iteration(e.iteration);
    it->set_worst_error_m(e.objective < 0 ? -error_scale / e.objective : 0.0);
    it->set_violation(e.violation);
    it->set_accepted(e.accepted);
    it->set_trust_radius(e.trust_radius);
    it->set_step(e.step);
    it->set_solver_iterations(e.solver_iterations);
    it->set_solver_time_s(e.solver_time_s);
    it->set_working_set_size(e.working_set_size);
    it->set_screening_rounds(e.screening_rounds);
    it->set_solver_termination(conic::TerminationName(e.solver_termination));
    if (e.x.size() == design.num_variables()) {  // the candidate's terms, for checks of every
                                                 // iterate against (6.14)
      const VectorXd rho_pzt = design.Rho(e.x, 0), rho_vcm = design.Rho(e.x, 1);
      it->mutable_rho_pzt()->Assign(rho_pzt.data(), rho_pzt.data() + rho_pzt.size());
      it->mutable_rho_vcm()->Assign(rho_vcm.data(), rho_vcm.data() + rho_vcm.size());
    }
  }
}

// The report a person reads.
std::string Report(const LoopData& data, const Settings& settings, const ccp::Summary& summary,
                   const v1::ResonantFilterResult& result) {
  std::ostringstream os;
  os << Format("resonant_filter: %d cases x %d points, %zu filters (%s), %s backend, %s\n",
               data.cases(), data.points(), settings.frequencies_hz.size(),
               settings.identified ? "at the peaks of |S d|" : "given",
               conic::BackendName(settings.backend), summary.BriefReport().c_str());
  os << "filter frequencies [Hz]:";
  for (double f : settings.frequencies_hz) os << ' ' << f;
  os << "\nworst |e| over the cases: " << result.worst_error_before_m() * 1e9 << " nm -> "
     << result.worst_error_after_m() * 1e9 << " nm; y_p,max " << result.stroke_limit_m() * 1e9
     << " nm\n";
  os << "case       max|e| before/after [nm]  RMS e before/after [nm]  stroke before/after [nm]  "
        "min|1+L| (bound)      phase dev [deg]\n";
  for (const v1::ResonantCaseResult& r : result.cases()) {
    os << Format(
        "%-10s %8.4f %8.4f (%+5.1f%%)  %7.4f %7.4f (%+5.1f%%)  %8.4f %8.4f          "
        "%.4f -> %.4f (%.4f)  %6.2f\n",
        r.name().c_str(), r.worst_error_before_m() * 1e9, r.worst_error_after_m() * 1e9,
        100 * (r.worst_error_after_m() / r.worst_error_before_m() - 1),
        r.rms_error_before_m() * 1e9, r.rms_error_after_m() * 1e9,
        100 * (r.rms_error_after_m() / r.rms_error_before_m() - 1), r.stroke_before_m() * 1e9,
        r.stroke_after_m() * 1e9, r.modulus_margin_before(), r.modulus_margin_after(),
        r.modulus_margin_bound(), r.max_phase_deviation_deg());
  }
  os << summary.FullReport();
  if (!result.outcome().explanation().empty()) {
    os << "not converged: " << result.outcome().explanation() << "\n";
  }
  return os.str();
}

// The headline figures: the worst |e| over the cases, and per case its worst |e|, RMS e and
// stroke [m], with the given loops and with the filters.
void AddMetrics(const v1::ResonantFilterResult& result, v1::DesignOutcome* outcome) {
  AddMetric(outcome, "worst_error", "m", result.worst_error_before_m(),
            result.worst_error_after_m(), v1::Metric::LOWER);
  for (const v1::ResonantCaseResult& r : result.cases()) {
    AddMetric(outcome, "worst_error", "m", r.worst_error_before_m(), r.worst_error_after_m(),
              v1::Metric::LOWER, r.name());
    AddMetric(outcome, "error_rms", "m", r.rms_error_before_m(), r.rms_error_after_m(),
              v1::Metric::LOWER, r.name());
    AddMetric(outcome, "stroke", "m", r.stroke_before_m(), r.stroke_after_m(), v1::Metric::LOWER,
              r.name());
  }
}

}  // namespace

Status AssembleResult(const v1::ResonantFilterRequest& request, const LoopData& data,
                      const Settings& settings, const GivenLoops& given,
                      const lti::ResonantFilter& shape, const ResonantDesign& design,
                      const VectorXd& x, const ccp::Summary& summary, Clock::time_point start,
                      v1::ResonantFilterResult* result) {
  result->Clear();
  result->mutable_freq_hz()->Assign(request.freq_hz().begin(), request.freq_hz().end());
  for (double f : settings.frequencies_hz) result->add_filter_frequencies_hz(f);
  result->set_frequencies_identified(settings.identified);
  if (Status s = FiltersToProto(data, settings, shape, design, x, result); !s.ok()) return s;
  CasesToProto(data, settings, given, design.Evaluate(x), result);
  CcpLogToProto(design, summary, given.error_scale, result);
  result->set_grid_points(data.points() * data.cases());
  result->set_design_time_s(Seconds(start));

  v1::DesignOutcome* outcome = result->mutable_outcome();
  outcome->set_feasible(summary.feasible);
  outcome->set_explanation(Explain(summary));
  // The conic solves over all CCP iterations and screening rounds.
  ccp::ToProto(summary, settings.backend, outcome->mutable_solver());
  outcome->set_report(Report(data, settings, summary, *result));
  AddMetrics(*result, outcome);
  return Status::Ok();
}

}  // namespace servotune::resonant_filter
