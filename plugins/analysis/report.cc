#include "report.h"

#include <cmath>
#include <string>

#include "analysis.h"
#include "servotune/sdk/text.h"

namespace servotune::analysis {
namespace {

// A signed value with two decimals, "inf" where there is no crossing of the kind.
std::string Signed(double v) { return std::isinf(v) ? "inf" : Format("%+.2f", v); }

// "value @ Hz" for a margin with its frequency, dashes where there is none.
std::string At(const std::string& value, double v, double hz) {
  return std::isinf(v) ? Format("%6s @ %7s", "inf", "-") : Format("%6s @ %7.2f", value.c_str(), hz);
}

std::string DelayMs(double s) { return std::isinf(s) ? "inf" : Format("%.4g", 1e3 * s); }

std::string DelaySamples(const v1::AllMargins& m) {
  return m.sample_time_s() > 0 && std::isfinite(m.delay_margin_s())
             ? Format("%.2f", m.delay_margin_samples())
             : "-";
}

// The upper and lower gain margins as the gain change that reaches -1: + for the rise, - for the
// fall (the sign MATLAB's allmargin gives in dB).
std::string UpperGm(const v1::AllMargins& m) {
  return At(Signed(m.upper_gain_margin_db()), m.upper_gain_margin_db(),
            m.upper_phase_crossover_hz());
}
std::string LowerGm(const v1::AllMargins& m) {
  return At(Signed(-m.lower_gain_margin_db()), m.lower_gain_margin_db(),
            m.lower_phase_crossover_hz());
}

// The allmargin lists of one loop or locus, one line per kind, and the conditional stability in
// words.
std::string Crossings(const std::string& who, const v1::AllMargins& m) {
  std::string text = who + " gain crossovers (|L| = 1):";
  if (m.gain_crossovers_hz_size() == 0) text += " none";
  for (int i = 0; i < m.gain_crossovers_hz_size(); ++i) {
    text += Format("%s %.2f Hz PM %+.2f deg DM %s ms", i == 0 ? "" : ",", m.gain_crossovers_hz(i),
                   m.phase_margins_deg(i), DelayMs(m.delay_margins_s(i)).c_str());
    if (i < m.delay_margins_samples_size())
      text += Format(" (%.2f samples)", m.delay_margins_samples(i));
  }
  text += "\n" + who + " phase crossovers (arg L = -180 deg):";
  if (m.phase_crossovers_hz_size() == 0) text += " none";
  for (int i = 0; i < m.phase_crossovers_hz_size(); ++i) {
    const double hz = m.phase_crossovers_hz(i);
    const char* side = hz == m.upper_phase_crossover_hz()   ? " (upper)"
                       : hz == m.lower_phase_crossover_hz() ? " (lower)"
                                                            : "";
    text += Format("%s %.2f Hz GM %+.2f dB%s", i == 0 ? "" : ",", hz, m.gain_margins_db(i), side);
  }
  text += "\n";
  if (m.conditionally_stable()) {
    text += Format(
        "%s is conditionally stable: a gain reduction by %.2f dB (at %.2f Hz) destabilises it",
        who.c_str(), m.lower_gain_margin_db(), m.lower_phase_crossover_hz());
    if (std::isfinite(m.upper_gain_margin_db()))
      text += Format(", as does a gain increase by %.2f dB (at %.2f Hz)", m.upper_gain_margin_db(),
                     m.upper_phase_crossover_hz());
    text += "\n";
  }
  return text;
}

std::string LoopName(const v1::LoopAnalysis& la) {
  return la.name().empty() ? std::to_string(la.loop() + 1) : la.name();
}

}  // namespace

std::string AnalysisReport(const v1::AnalysisRequest& request, const v1::AnalysisResult& result) {
  const Criteria criteria = CriteriaOf(request);
  // One format for the header and the rows, so the columns line up.
  const char* const row = "%-4s  %7s  %-16s  %7s  %11s  %-17s  %-17s  %-16s  %-25s  %19s  %s\n";
  std::string os = Format(
      row, "loop", "f_c[Hz]", "PM[deg] @ Hz", "DM[ms]", "DM[samples]", "upper GM[dB] @ Hz",
      "lower GM[dB] @ Hz", "modulus @ Hz",
      Format("circle(%g dB, %g deg) @ Hz", criteria.gain_margin_db, criteria.phase_margin_deg)
          .c_str(),
      "lambda(f_c/2..2f_c)", "Gershgorin @ Hz");
  for (const auto& la : result.loops()) {
    const auto& m = la.all_margins();
    const double fc = m.gain_crossovers_hz_size() > 0 ? m.gain_crossovers_hz(0) : 0.0;
    os += Format(
        row, LoopName(la).c_str(), fc > 0 ? Format("%.2f", fc).c_str() : "-",
        At(Signed(m.phase_margin_deg()), m.phase_margin_deg(), m.phase_margin_hz()).c_str(),
        DelayMs(m.delay_margin_s()).c_str(), DelaySamples(m).c_str(), UpperGm(m).c_str(),
        LowerGm(m).c_str(),
        Format("%6.3f @ %7.2f", m.modulus_margin(), m.modulus_margin_hz()).c_str(),
        Format("%+8.3f @ %7.2f", la.circle_distance(), la.circle_distance_hz()).c_str(),
        Format("%.3f", la.max_interaction_index()).c_str(),
        Format("%+7.3f @ %.2f", la.gershgorin_clearance(), la.gershgorin_clearance_hz()).c_str());
  }
  for (const auto& la : result.loops()) os += Crossings("loop " + LoopName(la), la.all_margins());
  for (const auto& r : result.rga()) {
    os += Format("RGA at %.2f Hz: |diag| =", r.frequency_hz());
    for (uint32_t i = 0; i < r.rga().rows(); ++i) {
      const int idx = static_cast<int>(i * r.rga().cols() + i);
      os += Format(" %.3f", std::hypot(r.rga().re(idx), r.rga().im(idx)));
    }
    os += Format(", RGA number %.3f\n", r.rga_number());
  }
  const v1::CharacteristicLoci& loci = result.loci();
  os += Format(
      "characteristic loci: min |1 + lambda| = %.3f at %.2f Hz (locus %u): %s the %.2f circle\n",
      loci.min_distance_to_minus_one(), loci.min_distance_hz(), loci.min_distance_locus() + 1,
      loci.outside_circle() ? "outside" : "INSIDE", criteria.circle_radius);
  if (loci.locus_margins_size() > 1) {
    // For one loop the locus is the loop itself, listed above.
    os += "characteristic loci margins (a gain, phase or delay change common to all loops):\n";
    for (int i = 0; i < loci.locus_margins_size(); ++i) {
      const v1::AllMargins& m = loci.locus_margins(i);
      os += Format(
          "locus %d: PM %s, DM %s ms, upper GM %s, lower GM %s\n", i + 1,
          At(Signed(m.phase_margin_deg()), m.phase_margin_deg(), m.phase_margin_hz()).c_str(),
          DelayMs(m.delay_margin_s()).c_str(), UpperGm(m).c_str(), LowerGm(m).c_str());
      os += Crossings("locus " + std::to_string(i + 1), m);
    }
  }
  os += Format("generalized Nyquist: %d encirclements of -1, %d integrators, closed loop %s\n",
               loci.encirclements(), result.poles_at_origin(),
               result.nyquist_stable() ? "stable" : "UNSTABLE");
  if (result.has_decoupling()) {
    os += Format("static decoupling at %.2f Hz: off-diagonal ratio %.3f -> %.3f\n",
                 result.decoupling().frequency_hz(), result.decoupling().offdiagonal_ratio_before(),
                 result.decoupling().offdiagonal_ratio_after());
  }
  return os;
}

}  // namespace servotune::analysis
