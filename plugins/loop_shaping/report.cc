// The report of a loop-shaping result (DesignOutcome.report): Procedure 13 step by step, then the
// two designs side by side as B's Table I and Fig. 10 compare them.
#include <cmath>
#include <numbers>
#include <string>

#include "result.h"
#include "servotune/sdk/decibel.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {
namespace {

std::string Vector(const Eigen::VectorXd& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += Format(i ? ", %.4g" : "%.4g", v[i]);
  return "[" + s + "]";
}

std::string PoleText(Complex p) {
  return Format("%.1f %+.1fj rad/s (%.1f Hz, zeta %.3f)", p.real(), p.imag(), PoleHz(p),
                PoleDamping(p));
}

// "stable, N 0, P 0, 9 at 0": encirclements, open-loop RHP poles (of C), poles at the origin.
std::string NyquistText(const mimo::NyquistResult& r) {
  return Format("%s, N %d, P %d, %d at 0", r.stable ? "stable" : "UNSTABLE", r.encirclements,
                r.closed_loop_unstable_poles + r.encirclements, r.poles_at_origin);
}

std::string Row(const char* label, const std::string& a, const std::string& b) {
  return Format("  %-30s %-28s %s\n", label, a.c_str(), b.c_str());
}

}  // namespace

std::string Report(const DesignInputs& in, const Directionality& d, const DesignEvaluation& a,
                   const DesignEvaluation& b) {
  const WeightOptions& w = in.weights;
  const Mode& first = in.plant.flexible.front();
  std::string r =
      "loop_shaping: H-infinity loop-shaping with multivariable weighting (Boeren et "
      "al., Procedure 13)\n";
  r += Format(
      "plant: %d x %d, %zu rigid-body and %zu flexible modes; first resonance %.2f Hz, "
      "zeta %.3g\n",
      in.plant.n, in.plant.n, in.plant.rigid.size(), in.plant.flexible.size(), first.omega_hz(),
      first.zeta);
  r += Format(
      "bands: integral action below f_1 = %g Hz, crossover %g Hz in [f_1, f_2] = [%g, %g] "
      "Hz, derivative action in [f_2, f_3] = [%g, %g] Hz, roll-off %g Hz\n",
      w.crossover_low_hz, w.crossover_hz, w.crossover_low_hz, w.crossover_high_hz,
      w.crossover_high_hz, w.damping_band_high_hz, w.rolloff_hz);
  r += "Step 1 (Prop. 9): singular values of sum c b^T (rigid) " +
       Vector(d.rigid_body_singular_values) + "\n";
  r += "Step 2/6: W_11 = T_u1 diag(k_i (s + w_1)/s) T_y1, k = " + Vector(a.weights.loop_gains) +
       "; W_2 second-order roll-off\n";
  r += "Step 3 (Prop. 11): singular values of P_flex(0) " + Vector(d.flexible_singular_values) +
       Format("; the first resonance lies on direction %d (alignment %.3f)\n", d.target,
              d.alignment);
  r += Format("Assumption 10: sigma_max(higher modes) / sigma_min(first %d) = %.3g (<= %.3g)\n",
              in.plant.n, d.assumption10_ratio, in.assumption10_max_ratio);
  r += Format(
      "Step 4/5: W_1 = W_11 + T_u2 W_12 T_y2, ||W_11^-1 T_u2 W_12 T_y2|| = %g at f_2 "
      "(k_12 = %.4g)\n\n",
      w.derivative_gain, b.weights.derivative_k12);
  r += Row("", "classical", "multivariable");
  r += Row("gamma_min", Format("%.6g", a.ncf.gamma_min), Format("%.6g", b.ncf.gamma_min));
  r += Row(Format("gamma (%.3g gamma_min)", in.ncf.gamma_factor).c_str(),
           Format("%.6g", a.ncf.gamma), Format("%.6g", b.ncf.gamma));
  r += Row("robust margin 1/gamma", Format("%.4f", 1.0 / a.ncf.gamma),
           Format("%.4f", 1.0 / b.ncf.gamma));
  r += Row("four-block peak on the grid", Format("%.6g", a.four_block_peak),
           Format("%.6g", b.four_block_peak));
  r += Row("Riccati residual X, Z",
           Format("%.1e, %.1e", a.ncf.control.relative_residual, a.ncf.filter.relative_residual),
           Format("%.1e, %.1e", b.ncf.control.relative_residual, b.ncf.filter.relative_residual));
  r += Row("controller order", std::to_string(a.controller.states()),
           std::to_string(b.controller.states()));
  r += Row("closed loop (eigenvalues)",
           Format("%s, max Re %.3g", a.closed_loop.stable ? "stable" : "UNSTABLE",
                  a.closed_loop.abscissa),
           Format("%s, max Re %.3g", b.closed_loop.stable ? "stable" : "UNSTABLE",
                  b.closed_loop.abscissa));
  r += Row("Nyquist on the model FRF", NyquistText(a.nyquist), NyquistText(b.nyquist));
  if (a.measured_nyquist && b.measured_nyquist)
    r += Row("Nyquist on the measured FRF", NyquistText(*a.measured_nyquist),
             NyquistText(*b.measured_nyquist));
  const Eigen::ArrayXd& grid = a.controller_frf.freq_hz;
  const double lo = in.performance_low_hz, hi = in.performance_high_hz;
  r += Row(Format("max sigma(SP) [%g, %g] Hz", lo, hi).c_str(),
           Format("%.2f dB", Db(MaxInBand(grid, a.sp.singular_values, lo, hi))),
           Format("%.2f dB", Db(MaxInBand(grid, b.sp.singular_values, lo, hi))));
  r += Row("  targeted direction", Format("%.2f dB", Db(MaxInBand(grid, a.sp.targeted, lo, hi))),
           Format("%.2f dB", Db(MaxInBand(grid, b.sp.targeted, lo, hi))));
  r += Row("  other directions", Format("%.2f dB", Db(MaxInBand(grid, a.sp.others, lo, hi))),
           Format("%.2f dB", Db(MaxInBand(grid, b.sp.others, lo, hi))));
  r += "\nTable I (closed-loop pole of the first resonance, tracked along the root locus):\n";
  r += "  plant          " +
       PoleText(std::polar(first.omega_rad_s, std::numbers::pi - std::acos(first.zeta))) + "\n";
  r += "  classical      " + PoleText(a.targeted_pole) + "\n";
  r += "  multivariable  " + PoleText(b.targeted_pole) + "\n";
  r += "  (B Table I on its stage: zeta 0.00437 -> 0.195 -> 0.529)\n";
  for (const DesignEvaluation* e : {&a, &b}) {
    r += Format("closed-loop poles in [f_2, f_3], %s:\n", e->name.c_str());
    for (const Complex& p : e->band_poles) r += "  " + PoleText(p) + "\n";
  }
  for (const DesignEvaluation* e : {&a, &b})
    for (const std::string& warning : e->warnings) r += "warning: " + warning + "\n";
  return r;
}

}  // namespace servotune::loop_shaping
