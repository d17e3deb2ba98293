// The peak_filter plugin's explanations (explanation.h).
#include "explanation.h"

#include "servotune/sdk/text.h"

namespace servotune::peak_filter {

std::string Relax(const std::string& family) {
  if (family.rfind("performance", 0) == 0) {
    return "a smaller alpha_min (the weight alpha |d| is above what any filter reaches), or a "
           "smaller initial filter gain rho_init / eta_init";
  }
  if (family.rfind("circle", 0) == 0) {
    return "smaller margins (gain_margin_db, phase_margin_deg) or a smaller filter gain "
           "(rho_init / eta_init, beta)";
  }
  if (family.rfind("gershgorin", 0) == 0) {
    return "better decoupling (a smaller interaction index), a narrower gershgorin_band, or a "
           "smaller filter gain (rho_init / eta_init, beta)";
  }
  return "";
}

namespace {

// When the loop without a filter already fails a family, the filter gain is not the cause.
std::string RelaxWithoutFilter(const std::string& family) {
  if (family.rfind("circle", 0) == 0) {
    return "smaller margins (gain_margin_db, phase_margin_deg), or retune the controller";
  }
  if (family.rfind("gershgorin", 0) == 0) {
    return "better decoupling (a smaller interaction index), or a narrower gershgorin_band";
  }
  return Relax(family);
}

}  // namespace

std::string Explain(const std::string& name, const AxisConstraints& constraints,
                    const AxisDesign& design, const Settings& cfg) {
  std::string why;
  // rho = eta gives F = 1.
  for (const FamilyMargin& m : constraints.Margins(cfg.rho_init, cfg.rho_init, cfg.alpha_min)) {
    if (m.name.rfind("performance", 0) != 0 && m.margin < 0) {
      why += Format(
          "; %s fails already without a filter, at %.4g Hz (relative margin %.3g %%), so no "
          "peak filter meets it; relax: %s",
          m.name.c_str(), m.freq_hz, 100 * m.margin, RelaxWithoutFilter(m.name).c_str());
    }
  }
  if (why.empty()) {
    for (const FamilyMargin& m : constraints.Margins(design.rho, design.eta, cfg.alpha_min)) {
      if (m.margin < 0) {
        why += Format(
            "; %s fails at %.4g Hz (relative margin %.3g %% at the closest point rho %.4g, eta "
            "%.4g); relax: %s",
            m.name.c_str(), m.freq_hz, 100 * m.margin, design.rho, design.eta,
            Relax(m.name).c_str());
      }
    }
  }
  return Format("%s: no peak filter meets (7.19)-(7.22) at alpha_min = %g", name.c_str(),
                cfg.alpha_min) +
         why;
}

std::string ExplainNoCrossover(const std::string& name, const Settings& cfg) {
  return Format(
      "%s: |P_ll C_l| never crosses 1 on the grid, so the Gershgorin band [%g, %g) x f_c is "
      "undefined",
      name.c_str(), cfg.band_lower, cfg.band_upper);
}

}  // namespace servotune::peak_filter
