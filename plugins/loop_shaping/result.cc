#include "result.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "servotune/sdk/decibel.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/solver_summary_proto.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void ToProto(const lti::StateSpace& s, v1::LoopShapingStateSpace* p) {
  WriteRealMatrix(s.A, p->mutable_a());
  WriteRealMatrix(s.B, p->mutable_b());
  WriteRealMatrix(s.C, p->mutable_c());
  WriteRealMatrix(s.D, p->mutable_d());
  p->set_sample_time_s(s.sample_time_s);
}

void ToProto(Complex pole, v1::LoopShapingPole* p) {
  p->set_re_rad_s(pole.real());
  p->set_im_rad_s(pole.imag());
  p->set_freq_hz(PoleHz(pole));
  p->set_zeta(PoleDamping(pole));
}

// One Riccati solve, named by its equation.
void ToProto(const riccati::CareSummary& s, const std::string& equation, v1::SolverSummary* p) {
  riccati::ToProto(s, p);
  p->set_solver(p->solver() + ", " + equation);
}

void ToProto(const mimo::NyquistResult& r, const std::string& data, v1::LoopShapingNyquist* p) {
  p->set_data(data);
  p->set_encirclements(r.encirclements);
  p->set_poles_at_origin(r.poles_at_origin);
  p->set_closed_loop_unstable_poles(r.closed_loop_unstable_poles);
  p->set_open_loop_unstable_poles(r.closed_loop_unstable_poles + r.encirclements);
  p->set_stable(r.stable);
  p->set_min_return_difference(r.min_return_difference.value);
  p->set_min_return_difference_hz(r.min_return_difference.freq_hz);
}

// The largest |change| in dB of the other directions' singular values of SP over the band.
double OtherChange(const DesignInputs& in, const DesignEvaluation& a, const DesignEvaluation& b,
                   const Eigen::ArrayXd& grid) {
  const Eigen::ArrayXXd change = (b.sp.others / a.sp.others).log10().abs() * 20.0;
  return MaxInBand(grid, change, in.performance_low_hz, in.performance_high_hz);
}

void FillDesign(const DesignInputs& in, const DesignEvaluation& d, v1::LoopShapingDesign* p) {
  p->set_name(d.name);
  p->set_gamma_min(d.ncf.gamma_min);
  p->set_gamma(d.ncf.gamma);
  p->set_robust_stability_margin(1.0 / d.ncf.gamma);
  p->set_achieved_gamma_grid(d.four_block_peak);
  ToProto(d.ncf.control, "control equation (X)", p->add_riccati());
  ToProto(d.ncf.filter, "filter equation (Z)", p->add_riccati());
  ToProto(d.weights.w1, p->mutable_w1());
  ToProto(d.weights.w2, p->mutable_w2());
  ToProto(d.shaped_plant, p->mutable_shaped_plant());
  ToProto(d.shaped_controller, p->mutable_shaped_controller());
  ToProto(d.controller, p->mutable_controller());
  if (d.controller_discrete) ToProto(*d.controller_discrete, p->mutable_controller_discrete());
  for (const EntryCascade& e : d.biquads) {
    v1::LoopShapingEntryFilter* f = p->add_controller_biquads();
    f->set_output(e.output);
    f->set_input(e.input);
    lti::ToProto(e.cascade, f->mutable_filter());
    f->mutable_filter()->set_name(Format("%s C[%d][%d]", d.name.c_str(), e.output, e.input));
    f->set_max_relative_error(e.max_relative_error);
  }
  frf::Frf c = d.controller_frf;
  c.name = d.name + " controller (negative feedback)";
  frf::ToProto(c, p->mutable_controller_frf());
  p->set_closed_loop_stable(d.closed_loop.stable);
  p->set_closed_loop_abscissa_rad_s(d.closed_loop.abscissa);
  for (const Complex& pole : d.band_poles) ToProto(pole, p->add_band_poles());
  ToProto(d.targeted_pole, p->mutable_targeted_pole());
  WriteRealMatrix(d.sp.singular_values.matrix(), p->mutable_sp_singular_values());
  for (double v : d.sp.targeted) p->add_sp_targeted(v);
  WriteRealMatrix(d.sp.others.matrix(), p->mutable_sp_other_singular_values());
  const Eigen::ArrayXd& grid = d.controller_frf.freq_hz;
  p->set_sp_max_in_band(
      MaxInBand(grid, d.sp.singular_values, in.performance_low_hz, in.performance_high_hz));
  p->set_sp_other_max_in_band(
      MaxInBand(grid, d.sp.others, in.performance_low_hz, in.performance_high_hz));
  ToProto(d.nyquist, "model", p->add_nyquist());
  if (d.measured_nyquist) ToProto(*d.measured_nyquist, "measured", p->add_nyquist());
  if (d.measured_sp) {
    WriteRealMatrix(d.measured_sp->singular_values.matrix(),
                    p->mutable_measured_sp_singular_values());
    p->set_measured_sp_max_in_band(MaxInBand(in.measured->freq_hz, d.measured_sp->singular_values,
                                             in.performance_low_hz, in.performance_high_hz));
  }
}

// Totals over the four Riccati solves (two per design).
void SolverTotals(const DesignEvaluation& a, const DesignEvaluation& b, v1::SolverSummary* s) {
  const riccati::CareSummary* all[] = {&a.ncf.control, &a.ncf.filter, &b.ncf.control,
                                       &b.ncf.filter};
  std::string report;
  const char* names[] = {"classical X", "classical Z", "multivariable X", "multivariable Z"};
  for (int i = 0; i < 4; ++i) {
    v1::SolverSummary part;
    riccati::ToProto(*all[i], &part);
    AddSolves(part, s);
    report += std::string(names[i]) + ": " + all[i]->BriefReport() + "\n";
  }
  s->set_solver("riccati_schur (LAPACK dgees, ordered Hamiltonian Schur form)");
  s->set_message(
      Format("4 Riccati equations, largest relative residual %.2e", s->primal_residual()));
  s->set_objective(b.ncf.gamma_min);
  s->set_full_report(report);
}

void FillOutcome(const DesignInputs& in, const DesignEvaluation& a, const DesignEvaluation& b,
                 v1::DesignOutcome* o) {
  std::string why;
  for (const DesignEvaluation* d : {&a, &b}) {
    if (!d->closed_loop.stable)
      why += Format("the %s closed loop is unstable (max Re of its poles %.3g rad/s); ",
                    d->name.c_str(), d->closed_loop.abscissa);
    else if (!d->nyquist.stable)
      why += Format(
          "the Nyquist count on the model FRF of the %s loop says unstable (%d "
          "closed-loop poles in the RHP) though its eigenvalues are stable: refine "
          "freq_hz around the resonances; ",
          d->name.c_str(), d->nyquist.closed_loop_unstable_poles);
    if (d->measured_nyquist && !d->measured_nyquist->stable)
      why += Format(
          "the %s controller does not stabilise the measured FRF (generalized Nyquist: "
          "%d closed-loop poles in the RHP): the model misses what the data shows; ",
          d->name.c_str(), d->measured_nyquist->closed_loop_unstable_poles);
  }
  o->set_feasible(why.empty());
  if (!why.empty()) o->set_explanation(why.substr(0, why.size() - 2));
  SolverTotals(a, b, o->mutable_solver());
  const std::string band = Format("[%g, %g] Hz", in.performance_low_hz, in.performance_high_hz);
  const Eigen::ArrayXd& grid = a.controller_frf.freq_hz;
  AddMetric(o, "targeted_pole_damping", "", PoleDamping(a.targeted_pole),
            PoleDamping(b.targeted_pole), v1::Metric::HIGHER, "first resonance, closed loop");
  AddMetric(o, "targeted_pole_frequency", "Hz", PoleHz(a.targeted_pole), PoleHz(b.targeted_pole),
            v1::Metric::BETTER_UNSPECIFIED, "first resonance, closed loop");
  AddMetric(
      o, "sp_max", "dB",
      Db(MaxInBand(grid, a.sp.singular_values, in.performance_low_hz, in.performance_high_hz)),
      Db(MaxInBand(grid, b.sp.singular_values, in.performance_low_hz, in.performance_high_hz)),
      v1::Metric::LOWER, "max sigma(SP) in " + band);
  AddMetric(o, "sp_targeted_max", "dB",
            Db(MaxInBand(grid, a.sp.targeted, in.performance_low_hz, in.performance_high_hz)),
            Db(MaxInBand(grid, b.sp.targeted, in.performance_low_hz, in.performance_high_hz)),
            v1::Metric::LOWER, "|u_j^T SP v_j| in " + band);
  AddMetric(o, "sp_other_directions_change", "dB", kNaN, OtherChange(in, a, b, grid),
            v1::Metric::LOWER, "max |change| of the other singular values of SP in " + band);
  AddMetric(o, "robust_stability_margin", "", 1.0 / a.ncf.gamma, 1.0 / b.ncf.gamma,
            v1::Metric::HIGHER, "1 / gamma");
  AddMetric(o, "gamma_min", "", a.ncf.gamma_min, b.ncf.gamma_min, v1::Metric::LOWER, "P_s");
  if (a.measured_sp && b.measured_sp)
    AddMetric(o, "measured_sp_max", "dB",
              Db(MaxInBand(in.measured->freq_hz, a.measured_sp->singular_values,
                           in.performance_low_hz, in.performance_high_hz)),
              Db(MaxInBand(in.measured->freq_hz, b.measured_sp->singular_values,
                           in.performance_low_hz, in.performance_high_hz)),
              v1::Metric::LOWER, "max sigma(SP) on the measured FRF in " + band);
}

}  // namespace

void FillResult(const DesignInputs& in, const Directionality& d, const DesignEvaluation& classical,
                const DesignEvaluation& multivariable, v1::LoopShapingResult* r) {
  WriteRealMatrix(d.t_u1, r->mutable_t_u1());
  WriteRealMatrix(d.t_y1, r->mutable_t_y1());
  for (double s : d.rigid_body_singular_values) r->add_rigid_body_singular_values(s);
  WriteRealMatrix(d.t_u2, r->mutable_t_u2());
  WriteRealMatrix(d.t_y2, r->mutable_t_y2());
  for (double s : d.flexible_singular_values) r->add_flexible_singular_values(s);
  r->set_assumption10_ratio(d.assumption10_ratio);
  r->set_targeted_direction(static_cast<uint32_t>(d.target));
  r->set_targeted_alignment(d.alignment);
  const Mode& first = in.plant.flexible.front();
  ToProto(std::polar(first.omega_rad_s, std::numbers::pi - std::acos(first.zeta)),
          r->mutable_plant_targeted_pole());
  FillDesign(in, classical, r->mutable_classical());
  FillDesign(in, multivariable, r->mutable_multivariable());
  for (double f : classical.controller_frf.freq_hz) r->add_freq_hz(f);
  r->set_crossover_hz(in.weights.crossover_hz);
  r->set_rolloff_hz(in.weights.rolloff_hz);
  r->set_derivative_gain(in.weights.derivative_gain);
  r->set_gamma_factor(in.ncf.gamma_factor);
  r->set_performance_low_hz(in.performance_low_hz);
  r->set_performance_high_hz(in.performance_high_hz);
  for (const DesignEvaluation* e : {&classical, &multivariable})
    for (const std::string& w : e->warnings) r->add_warnings(w);
  FillOutcome(in, classical, multivariable, r->mutable_outcome());
  r->mutable_outcome()->set_report(Report(in, d, classical, multivariable));
}

}  // namespace servotune::loop_shaping
