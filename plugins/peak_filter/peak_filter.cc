// The peak_filter plugin's method (peak_filter.h): the request read (request.h), each requested
// axis designed on its own SISO loop (axis_design.h, M §7.3), then every filter judged together in
// the MIMO loop (7.29), and the result assembled (result.h).
#include "peak_filter.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "design_state.h"
#include "explanation.h"
#include "request.h"
#include "result.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/text.h"

namespace servotune::peak_filter {
namespace {

// Axis l's problem (7.19)-(7.22), its checks at the initial filter, and its design.
Status DesignOneAxis(const StageData& stage, const Settings& cfg, const mimo::MarginCircle& circle,
                     int l, double frequency_hz, const AxisOptions& axis_options, AxisWork* w) {
  const Eigen::ArrayXd& f = stage.freq_hz();
  const int K = stage.points();
  w->axis = l;
  w->frequency_hz = frequency_hz;
  AxisProblem& p = w->problem;
  p.freq_hz = f;
  p.loop = stage.plant.entry(l, l) * stage.controller[l];  // L0 = P_ll C_l
  p.disturbance_abs = Column(stage.disturbance, l).abs();
  p.circle = circle;
  p.beta = cfg.beta;
  StatusOr<lti::PeakFilter::Bases> bases =
      lti::PeakFilter::AffineBases(frequency_hz, f, cfg.sample_time_s);
  if (!bases.ok()) {
    return InvalidArgument(bases.status().field() == "sample_time_s"
                               ? std::string("sample_time_s")
                               : Format("peak_frequency_hz[%d]", l),
                           bases.status().message());
  }
  p.bases = *bases;
  StatusOr<mimo::LoopMargins> margins = mimo::SisoMargins(f, p.loop);
  if (!margins.ok()) return margins.status();
  // f_c: the first gain crossover of L0 without the filter (M §7.4.2); lambda only in the band.
  w->crossover_hz = margins->gain_crossings.empty() ? 0.0 : margins->gain_crossings[0].freq_hz;
  p.interaction = Eigen::ArrayXd::Zero(K);
  if (w->crossover_hz > 0) {
    for (int k = 0; k < K; ++k) {
      if (f[k] >= cfg.band_lower * w->crossover_hz && f[k] < cfg.band_upper * w->crossover_hz)
        p.interaction[k] = stage.interaction[k];
    }
  }

  StatusOr<AxisConstraints> constraints = AxisConstraints::Build(p);
  if (!constraints.ok()) return constraints.status();
  // The initial filter at alpha_min; its largest alpha when it is robustly stable (else 0).
  w->initial_checks = constraints->Margins(cfg.rho_init, cfg.eta_init, cfg.alpha_min);
  bool initial_robust = true;
  for (const FamilyMargin& m : w->initial_checks)
    initial_robust = initial_robust && (m.name.rfind("performance", 0) == 0 || m.margin >= 0);
  w->alpha_initial_filter =
      initial_robust ? constraints->MaxPerformanceAlpha(cfg.rho_init, cfg.eta_init) : 0.0;

  if (w->crossover_hz <= 0) {
    w->explanation = ExplainNoCrossover(stage.AxisName(l), cfg);
    return Status::Ok();
  }
  StatusOr<AxisDesign> design = DesignAxis(p, axis_options);
  if (!design.ok()) return design.status();
  w->design = std::move(*design);
  if (!w->design.feasible)
    w->explanation = Explain(stage.AxisName(l), *constraints, w->design, cfg);
  return Status::Ok();
}

// Each selected axis on its own (M §7.3), reporting progress per bisection trial.
StatusOr<std::vector<AxisWork>> DesignAxes(const v1::PeakFilterRequest& request,
                                           const StageData& stage, const Settings& cfg,
                                           const mimo::MarginCircle& circle,
                                           const AxisSelection& selection,
                                           const plugin::Context& context) {
  const std::vector<int>& axes = selection.axes;
  AxisOptions axis_options;
  axis_options.alpha_min = cfg.alpha_min;
  axis_options.alpha_max = cfg.alpha_max;
  axis_options.tolerance = cfg.tolerance;
  axis_options.rho_init = cfg.rho_init;
  axis_options.eta_init = cfg.eta_init;
  axis_options.backend = cfg.backend;
  axis_options.keep_ccp_reports = !request.omit_log();
  std::vector<AxisWork> work(axes.size());
  for (size_t ai = 0; ai < axes.size(); ++ai) {
    if (context.cancelled()) return plugin::Context::Cancelled();
    const int l = axes[ai];
    const std::string name = stage.AxisName(l);
    // Progress per bisection trial (about 11 per axis with the defaults).
    axis_options.keep_going = [&](int trial, double alpha) {
      const double done = static_cast<double>(ai) + std::min(0.95, trial / 12.0);
      context.Report(done / static_cast<double>(axes.size()), trial, alpha,
                     name + Format(": bisection trial %d, alpha %.4g", trial + 1, alpha));
      return !context.cancelled();
    };
    work[ai].peak_index = selection.peak_index[l];
    const double given = request.peak_frequency_hz_size() ? request.peak_frequency_hz(l) : 0.0;
    const double frequency_hz = given != 0.0 ? given : stage.freq_hz()[work[ai].peak_index];
    if (Status s = DesignOneAxis(stage, cfg, circle, l, frequency_hz, axis_options, &work[ai]);
        !s.ok()) {
      return s;
    }
    context.Report(static_cast<double>(ai + 1) / static_cast<double>(axes.size()),
                   static_cast<int64_t>(ai + 1), work[ai].design.alpha,
                   name + (work[ai].design.feasible ? ": designed" : ": infeasible"));
  }
  return work;
}

// Every filter together: S_w = (I + P C F)^-1, e_w = S_w S^-1 e (7.29), and the loci of P C F.
StatusOr<WithFilters> EvaluateWithFilters(const StageData& stage,
                                          const std::vector<AxisWork>& work) {
  const Eigen::ArrayXd& f = stage.freq_hz();
  const int n = stage.n();
  WithFilters with;
  with.filter.assign(n, Eigen::ArrayXcd::Ones(stage.points()));
  for (const AxisWork& w : work) {
    if (!w.design.feasible) continue;
    with.filter[w.axis] =
        w.problem.bases.numerator.At(w.design.rho) / w.problem.bases.denominator.At(w.design.eta);
  }
  std::vector<Eigen::ArrayXcd> cf(n);
  for (int l = 0; l < n; ++l) cf[l] = stage.controller[l] * with.filter[l];
  StatusOr<frf::Frf> CF = frf::Diagonal(f, cf);
  if (!CF.ok()) return CF.status();
  StatusOr<frf::Frf> loop_w = mimo::LoopGain(stage.plant, *CF);
  if (!loop_w.ok()) return loop_w.status();
  StatusOr<frf::Frf> sensitivity_w = mimo::Sensitivity(*loop_w);
  if (!sensitivity_w.ok()) return sensitivity_w.status();
  StatusOr<frf::Frf> e_w = frf::Multiply(*sensitivity_w, stage.disturbance);
  if (!e_w.ok()) return e_w.status();
  StatusOr<mimo::GridMinimum> loci_before = mimo::MinimumLociDistance(stage.loop);
  StatusOr<mimo::GridMinimum> loci_after = mimo::MinimumLociDistance(*loop_w);
  if (!loci_before.ok()) return loci_before.status();
  if (!loci_after.ok()) return loci_after.status();
  with.sensitivity = std::move(*sensitivity_w);
  with.predicted_error = std::move(*e_w);
  with.loci_before = *loci_before;
  with.loci_after = *loci_after;
  return with;
}

}  // namespace

double SpectrumRms(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& spectrum) {
  const Eigen::Index K = freq_hz.size();
  if (K < 2) return 0.0;
  const Eigen::ArrayXd power = spectrum.abs2();
  const Eigen::ArrayXd df = freq_hz.tail(K - 1) - freq_hz.head(K - 1);
  return std::sqrt((0.5 * df * (power.head(K - 1) + power.tail(K - 1))).sum());
}

Status DesignPeakFilters(const v1::PeakFilterRequest& request, v1::PeakFilterResult* result,
                         const plugin::Context& context) {
  const Clock::time_point start = Clock::now();
  *result = v1::PeakFilterResult();
  StatusOr<StageData> stage = ReadStageData(request);
  if (!stage.ok()) return stage.status();
  StatusOr<Settings> settings = ReadSettings(request);
  if (!settings.ok()) return settings.status();
  if (Status s = CheckNyquist(settings->sample_time_s, stage->freq_hz()); !s.ok()) return s;
  StatusOr<mimo::MarginCircle> circle =
      mimo::MarginCircleFrom(settings->gain_margin_db, settings->phase_margin_deg);
  if (!circle.ok()) return circle.status();
  StatusOr<AxisSelection> selection = SelectAxes(request, *stage);
  if (!selection.ok()) return selection.status();

  StatusOr<std::vector<AxisWork>> work =
      DesignAxes(request, *stage, *settings, *circle, *selection, context);
  if (!work.ok()) return work.status();
  StatusOr<WithFilters> with = EvaluateWithFilters(*stage, *work);
  if (!with.ok()) return with.status();
  return AssembleResult(request, *stage, *settings, *circle, *work, *with, start, result);
}

}  // namespace servotune::peak_filter
