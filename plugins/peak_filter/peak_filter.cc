// The peak_filter plugin's method (peak_filter.h): request validation, the per-axis designs
// (axis_design.h), the MIMO evaluation with every filter, and the result.
#include "peak_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "axis_design.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/text.h"

namespace servotune::peak_filter {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Defaults of M §7.4.2.
constexpr double kGainMarginDb = 4.0;
constexpr double kPhaseMarginDeg = 20.0;
constexpr double kBeta = 2.0;
constexpr double kAlphaMin = 1e5;
constexpr double kAlphaMax = 1e7;
constexpr double kTolerance = 1.01;
constexpr double kRhoInit = 1e-2;
constexpr double kEtaInit = 1e-3;
constexpr double kBandLower = 0.5;
constexpr double kBandUpper = 2.0;
// A "clear peak" (default axes): the largest local maximum of |e_l| at least this many times the
// median of |e_l| over [f / 2, 2 f] (6 dB).
constexpr double kClearPeakRatio = 2.0;

using Complex = std::complex<double>;

std::string Number(double v) { return Format("%.17g", v); }

double Db(double magnitude) { return 20.0 * std::log10(magnitude); }

// A parameter that takes its default when 0; otherwise it must satisfy `ok`.
template <typename Predicate>
StatusOr<double> Parameter(double value, double default_value, const char* field,
                           const char* requirement, Predicate ok) {
  if (value == 0.0) return default_value;
  if (!std::isfinite(value) || !ok(value)) {
    return InvalidArgument(field, Number(value) + " " + requirement);
  }
  return value;
}

// The settings of the request with its defaults filled in.
struct Settings {
  double gain_margin_db, phase_margin_deg, beta, alpha_min, alpha_max, tolerance;
  double rho_init, eta_init, band_lower, band_upper, sample_time_s;
  conic::Backend backend;
};

StatusOr<Settings> ReadSettings(const v1::PeakFilterRequest& r) {
  Settings s;
  auto positive = [](double v) { return v > 0; };
  auto gm =
      Parameter(r.gain_margin_db(), kGainMarginDb, "gain_margin_db", "is not positive", positive);
  if (!gm.ok()) return gm.status();
  s.gain_margin_db = *gm;
  auto pm = Parameter(r.phase_margin_deg(), kPhaseMarginDeg, "phase_margin_deg",
                      "is not in (0, 90) deg", [](double v) { return v > 0 && v < 90; });
  if (!pm.ok()) return pm.status();
  s.phase_margin_deg = *pm;
  auto beta = Parameter(r.beta(), kBeta, "beta", "is not greater than 1 (7.22)",
                        [](double v) { return v > 1; });
  if (!beta.ok()) return beta.status();
  s.beta = *beta;
  auto amin = Parameter(r.alpha_min(), kAlphaMin, "alpha_min", "is not positive", positive);
  if (!amin.ok()) return amin.status();
  s.alpha_min = *amin;
  auto amax = Parameter(r.alpha_max(), kAlphaMax, "alpha_max", "is not positive", positive);
  if (!amax.ok()) return amax.status();
  s.alpha_max = *amax;
  if (s.alpha_max < s.alpha_min) {
    return InvalidArgument("alpha_max",
                           Number(s.alpha_max) + " is less than alpha_min " + Number(s.alpha_min));
  }
  auto tol = Parameter(r.tolerance(), kTolerance, "tolerance", "is not greater than 1",
                       [](double v) { return v > 1; });
  if (!tol.ok()) return tol.status();
  s.tolerance = *tol;
  auto rho = Parameter(r.rho_init(), kRhoInit, "rho_init", "is not in (0, 1] (7.22)",
                       [](double v) { return v > 0 && v <= 1; });
  if (!rho.ok()) return rho.status();
  s.rho_init = *rho;
  auto eta = Parameter(r.eta_init(), kEtaInit, "eta_init", "is not positive", positive);
  if (!eta.ok()) return eta.status();
  s.eta_init = *eta;
  if (s.beta * s.eta_init > s.rho_init) {
    return InvalidArgument("eta_init", Format("%.17g: beta * eta_init = %.6g exceeds rho_init %.6g "
                                              "(7.22: beta eta <= rho)",
                                              s.eta_init, s.beta * s.eta_init, s.rho_init));
  }
  s.band_lower = kBandLower;
  s.band_upper = kBandUpper;
  if (r.gershgorin_band_size() != 0) {
    if (r.gershgorin_band_size() != 2) {
      return InvalidArgument("gershgorin_band", "has " + std::to_string(r.gershgorin_band_size()) +
                                                    " entries; give [lower, upper] or nothing");
    }
    s.band_lower = r.gershgorin_band(0);
    s.band_upper = r.gershgorin_band(1);
    if (!(std::isfinite(s.band_lower) && s.band_lower > 0)) {
      return InvalidArgument("gershgorin_band[0]", Number(s.band_lower) + " is not positive");
    }
    if (!(std::isfinite(s.band_upper) && s.band_upper > s.band_lower)) {
      return InvalidArgument(
          "gershgorin_band[1]",
          Number(s.band_upper) + " is not greater than the lower bound " + Number(s.band_lower));
    }
  }
  if (r.solver().empty() || r.solver() == "native") {
    s.backend = conic::Backend::kNative;
  } else if (r.solver() == "ipopt") {
    s.backend = conic::Backend::kIpopt;
  } else {
    return InvalidArgument("solver", "'" + r.solver() + "' is not native or ipopt");
  }
  s.sample_time_s = r.sample_time_s();
  if (!std::isfinite(s.sample_time_s) || s.sample_time_s < 0) {
    return InvalidArgument("sample_time_s", Number(s.sample_time_s) + " is not >= 0");
  }
  return s;
}

// The discrete filter is designed as implemented on the whole grid: the grid must lie below the
// Nyquist frequency.
Status CheckNyquist(double sample_time_s, const Eigen::ArrayXd& freq_hz) {
  if (sample_time_s > 0 && freq_hz[freq_hz.size() - 1] >= 0.5 / sample_time_s) {
    return InvalidArgument(
        "sample_time_s",
        Format("%.17g s: the Nyquist frequency %.6g Hz is not above the grid's last %.6g Hz",
               sample_time_s, 0.5 / sample_time_s, freq_hz[freq_hz.size() - 1]));
  }
  return Status::Ok();
}

// The index of the largest interior local maximum of |x|, or -1.
int LargestPeak(const Eigen::ArrayXd& magnitude) {
  int best = -1;
  for (int k = 1; k + 1 < magnitude.size(); ++k) {
    if (magnitude[k] >= magnitude[k - 1] && magnitude[k] > magnitude[k + 1] &&
        (best < 0 || magnitude[k] > magnitude[best])) {
      best = k;
    }
  }
  return best;
}

bool IsClearPeak(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXd& magnitude, int k) {
  if (k < 0) return false;
  std::vector<double> around;
  for (int i = 0; i < freq_hz.size(); ++i) {
    if (freq_hz[i] >= freq_hz[k] / 2 && freq_hz[i] <= freq_hz[k] * 2)
      around.push_back(magnitude[i]);
  }
  std::nth_element(around.begin(), around.begin() + around.size() / 2, around.end());
  return magnitude[k] >= kClearPeakRatio * around[around.size() / 2];
}

int NearestIndex(const Eigen::ArrayXd& freq_hz, double f) {
  Eigen::Index k = 0;
  (freq_hz - f).abs().minCoeff(&k);
  return static_cast<int>(k);
}

// What to relax when a family fails (M §7.4.2: a smaller filter gain, smaller margins, better
// decoupling).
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

// An n x 1 FRF's column as a K-vector.
Eigen::ArrayXcd Column(const frf::Frf& x, int o) { return x.entry(o, 0); }

// The request's data, validated, and the closed loop without filters.
struct StageData {
  frf::Frf plant;                           // P, n x n
  std::vector<Eigen::ArrayXcd> controller;  // C_l, the diagonal (7.3)
  frf::Frf loop;                            // L = P C
  frf::Frf sensitivity;                     // S = (I + P C)^-1
  frf::Frf error;                           // e, n x 1
  frf::Frf disturbance;                     // d = S^-1 e (7.10), n x 1
  Eigen::ArrayXd interaction;               // lambda(w_k), the Perron root of |P_lm / P_mm| (7.16)
  std::string spectrum_field;               // the spectrum given: "error_spectrum" or
                                            // "disturbance_spectrum"
  int n() const { return plant.outputs; }
  int points() const { return plant.points(); }
  const Eigen::ArrayXd& freq_hz() const { return plant.freq_hz; }
  std::string AxisName(int l) const {
    return static_cast<int>(plant.output_names.size()) > l && !plant.output_names[l].empty()
               ? plant.output_names[l]
               : Format("axis %d", l);
  }
};

StatusOr<StageData> ReadStageData(const v1::PeakFilterRequest& request) {
  StageData stage;
  if (!request.has_plant()) return InvalidArgument("plant", "is missing");
  if (!request.has_controller()) return InvalidArgument("controller", "is missing");
  StatusOr<frf::Frf> plant = frf::FromProto(request.plant());
  if (!plant.ok()) return plant.status().WithFieldPrefix("plant");
  stage.plant = std::move(*plant);
  const frf::Frf& P = stage.plant;
  const int n = P.outputs;
  if (P.inputs != n) {
    return InvalidArgument("plant.inputs", std::to_string(P.outputs) + " outputs x " +
                                               std::to_string(P.inputs) +
                                               " inputs: the plant must be square");
  }
  if (P.points() < 3) {
    return InvalidArgument("plant.freq_hz", "has " + std::to_string(P.points()) +
                                                " points; the design needs at least 3");
  }
  StatusOr<frf::Frf> controller = frf::FromProto(request.controller());
  if (!controller.ok()) return controller.status().WithFieldPrefix("controller");
  if (controller->outputs != n || controller->inputs != n) {
    return InvalidArgument("controller.outputs",
                           Format("the controller is %d x %d; the plant is %d x %d",
                                  controller->outputs, controller->inputs, n, n));
  }
  if (Status s = frf::SameGrid(P, *controller, "plant", "controller"); !s.ok()) return s;
  if (!request.allow_offdiagonal_controller()) {
    for (int o = 0; o < n; ++o) {
      for (int i = 0; i < n; ++i) {
        if (o == i) continue;
        Eigen::Index k = 0;
        const Eigen::ArrayXcd entry = controller->entry(o, i);
        if (entry.abs().maxCoeff(&k) > 0) {
          // Name the part that is non-zero there (the real one when both are).
          const char* part = entry[k].real() != 0.0 ? "re" : "im";
          return InvalidArgument(
              Format("controller.%s[k=%d][out=%d][in=%d]", part, static_cast<int>(k), o, i),
              "the off-diagonal entry is not zero: the method uses a diagonal controller (7.3); "
              "set allow_offdiagonal_controller to use only its diagonal");
        }
      }
    }
  }
  for (int l = 0; l < n; ++l) stage.controller.push_back(controller->entry(l, l));
  StatusOr<frf::Frf> C = frf::Diagonal(P.freq_hz, stage.controller);
  if (!C.ok()) return C.status();

  const bool has_error = request.has_error_spectrum();
  if (has_error == request.has_disturbance_spectrum()) {
    return InvalidArgument("error_spectrum",
                           has_error ? "and disturbance_spectrum are both given; give one"
                                     : "is missing (give error_spectrum or disturbance_spectrum)");
  }
  stage.spectrum_field = has_error ? "error_spectrum" : "disturbance_spectrum";
  StatusOr<frf::Frf> spectrum =
      frf::FromProto(has_error ? request.error_spectrum() : request.disturbance_spectrum());
  if (!spectrum.ok()) return spectrum.status().WithFieldPrefix(stage.spectrum_field);
  if (spectrum->outputs != n || spectrum->inputs != 1) {
    return InvalidArgument(stage.spectrum_field + ".outputs",
                           Format("the spectrum is %d x %d; it must be %d x 1 (one per axis)",
                                  spectrum->outputs, spectrum->inputs, n));
  }
  if (Status s = frf::SameGrid(P, *spectrum, "plant", stage.spectrum_field); !s.ok()) return s;

  StatusOr<frf::Frf> loop = mimo::LoopGain(P, *C);
  if (!loop.ok()) return loop.status();
  stage.loop = std::move(*loop);
  StatusOr<frf::Frf> sensitivity = mimo::Sensitivity(stage.loop);
  if (!sensitivity.ok()) return sensitivity.status().WithFieldPrefix("plant");
  stage.sensitivity = std::move(*sensitivity);
  if (has_error) {
    stage.error = std::move(*spectrum);
    StatusOr<frf::Frf> le = frf::Multiply(stage.loop, stage.error);
    if (!le.ok()) return le.status();
    StatusOr<frf::Frf> d = frf::Add(stage.error, *le);  // (7.10): d = (I + P C) e
    if (!d.ok()) return d.status();
    stage.disturbance = std::move(*d);
  } else {
    stage.disturbance = std::move(*spectrum);
    StatusOr<frf::Frf> e = frf::Multiply(stage.sensitivity, stage.disturbance);  // e = S d
    if (!e.ok()) return e.status();
    stage.error = std::move(*e);
  }
  StatusOr<Eigen::ArrayXd> interaction = mimo::InteractionIndex(P);  // (7.16)
  if (!interaction.ok()) return interaction.status().WithFieldPrefix("plant");
  stage.interaction = std::move(*interaction);
  return stage;
}

// The axes to design and, per plant axis, the grid index of its filter frequency (-1: none).
struct AxisSelection {
  std::vector<int> axes;
  std::vector<int> peak_index;
};

StatusOr<AxisSelection> SelectAxes(const v1::PeakFilterRequest& request, const StageData& stage) {
  const int n = stage.n(), K = stage.points();
  const Eigen::ArrayXd& f = stage.freq_hz();
  if (request.peak_frequency_hz_size() != 0 && request.peak_frequency_hz_size() != n) {
    return InvalidArgument("peak_frequency_hz",
                           Format("has %d entries; give none or one per axis (%d)",
                                  request.peak_frequency_hz_size(), n));
  }
  AxisSelection selection;
  std::set<int> seen;
  for (int i = 0; i < request.axes_size(); ++i) {
    const uint32_t a = request.axes(i);
    if (a >= static_cast<uint32_t>(n)) {
      return InvalidArgument(Format("axes[%d]", i),
                             Format("%u is not an axis of the %d x %d plant", a, n, n));
    }
    if (!seen.insert(static_cast<int>(a)).second) {
      return InvalidArgument(Format("axes[%d]", i), Format("%u is given twice", a));
    }
    selection.axes.push_back(static_cast<int>(a));
  }
  const bool default_axes = selection.axes.empty();
  selection.peak_index.assign(n, -1);
  for (int l = 0; l < n; ++l) {
    const double given = request.peak_frequency_hz_size() ? request.peak_frequency_hz(l) : 0.0;
    const Eigen::ArrayXd magnitude = Column(stage.error, l).abs();
    if (given != 0.0) {
      if (!std::isfinite(given) || given <= f[0] || given >= f[K - 1]) {
        return InvalidArgument(Format("peak_frequency_hz[%d]", l),
                               Number(given) + " Hz is not inside the grid (" + Number(f[0]) +
                                   ", " + Number(f[K - 1]) + ") Hz");
      }
      selection.peak_index[l] = NearestIndex(f, given);
    } else {
      selection.peak_index[l] = LargestPeak(magnitude);
    }
    if (default_axes && IsClearPeak(f, magnitude, selection.peak_index[l]))
      selection.axes.push_back(l);
  }
  if (selection.axes.empty()) {
    return InvalidArgument(stage.spectrum_field,
                           "no axis has a clear peak (6 dB above its surroundings); name the "
                           "axes and peak_frequency_hz");
  }
  for (int l : selection.axes) {
    if (selection.peak_index[l] < 0) {
      return InvalidArgument(Format("peak_frequency_hz[%d]", l),
                             "is 0 and the error spectrum of this axis has no interior peak");
    }
  }
  return selection;
}

struct AxisWork {
  int axis = 0;
  int peak_index = 0;
  double frequency_hz = 0.0;
  double crossover_hz = 0.0;
  AxisProblem problem;
  AxisDesign design;
  std::string explanation;  // non-empty: infeasible (or not designable)
};

// Why axis `name` has no design: the loop without a filter (F = 1) already failing a robustness
// family is the cause; otherwise what fails at the CCP's closest point.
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

// Axis l's problem (7.19)-(7.22), its margins without the filter and its checks at the initial
// filter into `out`, and its design (axis_design.h).
Status DesignOneAxis(const StageData& stage, const Settings& cfg, const mimo::MarginCircle& circle,
                     int l, double frequency_hz, const AxisOptions& axis_options, AxisWork* w,
                     v1::PeakFilterAxis* out) {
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
  out->set_axis(static_cast<uint32_t>(l));
  out->set_name(stage.AxisName(l));
  out->set_frequency_hz(frequency_hz);
  out->set_crossover_hz(w->crossover_hz);
  out->set_gershgorin_band_lower_hz(cfg.band_lower * w->crossover_hz);
  out->set_gershgorin_band_upper_hz(cfg.band_upper * w->crossover_hz);
  out->set_max_interaction_index(p.interaction.maxCoeff());
  if (Status s = LoopMarginsProto(f, p.loop, p.interaction, circle, out->mutable_before());
      !s.ok()) {
    return s;
  }

  StatusOr<AxisConstraints> constraints = AxisConstraints::Build(p);
  if (!constraints.ok()) return constraints.status();
  // The initial filter at alpha_min; its largest alpha when it is robustly stable (else 0).
  const auto initial = constraints->Margins(cfg.rho_init, cfg.eta_init, cfg.alpha_min);
  for (const FamilyMargin& m : initial) ToProto(m, out->add_initial_checks());
  bool initial_robust = true;
  for (const FamilyMargin& m : initial)
    initial_robust = initial_robust && (m.name.rfind("performance", 0) == 0 || m.margin >= 0);
  out->set_alpha_initial_filter(
      initial_robust ? constraints->MaxPerformanceAlpha(cfg.rho_init, cfg.eta_init) : 0.0);

  if (w->crossover_hz <= 0) {
    w->explanation = Format(
        "%s: |P_ll C_l| never crosses 1 on the grid, so the Gershgorin band [%g, %g) x f_c is "
        "undefined",
        stage.AxisName(l).c_str(), cfg.band_lower, cfg.band_upper);
    return Status::Ok();
  }
  StatusOr<AxisDesign> design = DesignAxis(p, axis_options);
  if (!design.ok()) return design.status();
  w->design = std::move(*design);
  if (!w->design.feasible)
    w->explanation = Explain(stage.AxisName(l), *constraints, w->design, cfg);
  return Status::Ok();
}

// The design of one axis into its proto, with everything judged with every filter in place:
// its margins with F, |S_ll| at the peak and the RMS from the MIMO closed loops.
Status AxisToProto(const v1::PeakFilterRequest& request, const StageData& stage,
                   const Settings& cfg, const mimo::MarginCircle& circle, const AxisWork& w,
                   const Eigen::ArrayXcd& filter, const frf::Frf& sensitivity_w,
                   v1::PeakFilterAxis* out) {
  const AxisDesign& ad = w.design;
  const int l = w.axis;
  const bool feasible = w.explanation.empty() && ad.feasible;
  out->set_feasible(feasible);
  out->set_rho(ad.rho);
  out->set_eta(ad.eta);
  out->set_alpha(ad.alpha);
  out->set_alpha_infeasible(ad.alpha_infeasible);
  out->set_peak_gain_db(ad.eta > 0 ? Db(ad.rho / ad.eta) : kInf);
  out->set_time_s(ad.time_s);
  out->set_sensitivity_at_peak_db_before(Db(std::abs(stage.sensitivity.entry(l, l)[w.peak_index])));
  out->set_sensitivity_at_peak_db_after(Db(std::abs(sensitivity_w.entry(l, l)[w.peak_index])));
  out->set_explanation(w.explanation);
  v1::SolverSummary* solver = out->mutable_solver();
  solver->set_solver(conic::BackendName(cfg.backend));
  solver->set_termination(feasible ? "converged" : "infeasible");
  solver->set_message(ad.bisection_report.substr(0, ad.bisection_report.find('\n')));
  solver->set_iterations(ad.solver_iterations);
  solver->set_objective(ad.slack);
  solver->set_solve_time_s(ad.solver_time_s);
  if (!request.omit_log()) solver->set_full_report(ad.bisection_report);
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
  if (!feasible) {
    *out->mutable_after() = out->before();
    return Status::Ok();
  }
  StatusOr<AxisConstraints> constraints = AxisConstraints::Build(w.problem);
  if (!constraints.ok()) return constraints.status();
  for (const FamilyMargin& m : constraints->Margins(ad.rho, ad.eta, ad.alpha))
    ToProto(m, out->add_final_checks());
  if (Status s = LoopMarginsProto(stage.freq_hz(), w.problem.loop * filter, w.problem.interaction,
                                  circle, out->mutable_after());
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
  const auto start = std::chrono::steady_clock::now();
  *result = v1::PeakFilterResult();
  StatusOr<StageData> read = ReadStageData(request);
  if (!read.ok()) return read.status();
  const StageData& stage = *read;
  const Eigen::ArrayXd& f = stage.freq_hz();
  const int n = stage.n(), K = stage.points();
  StatusOr<Settings> settings = ReadSettings(request);
  if (!settings.ok()) return settings.status();
  const Settings& cfg = *settings;
  if (Status s = CheckNyquist(cfg.sample_time_s, f); !s.ok()) return s;
  StatusOr<mimo::MarginCircle> circle =
      mimo::MarginCircleFrom(cfg.gain_margin_db, cfg.phase_margin_deg);
  if (!circle.ok()) return circle.status();
  StatusOr<AxisSelection> selection = SelectAxes(request, stage);
  if (!selection.ok()) return selection.status();
  const std::vector<int>& axes = selection->axes;

  // ---- each axis on its own (M §7.3) -----------------------------------------------------------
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
    work[ai].peak_index = selection->peak_index[l];
    const double given = request.peak_frequency_hz_size() ? request.peak_frequency_hz(l) : 0.0;
    if (Status s =
            DesignOneAxis(stage, cfg, *circle, l, given != 0.0 ? given : f[work[ai].peak_index],
                          axis_options, &work[ai], result->add_axes());
        !s.ok()) {
      return s;
    }
    context.Report(static_cast<double>(ai + 1) / static_cast<double>(axes.size()),
                   static_cast<int64_t>(ai + 1), work[ai].design.alpha,
                   name + (work[ai].design.feasible ? ": designed" : ": infeasible"));
  }

  // ---- every filter together: S_w = (I + P C F)^-1, e_w = S_w S^-1 e (7.29) --------------------
  std::vector<Eigen::ArrayXcd> filter(n, Eigen::ArrayXcd::Ones(K));
  for (const AxisWork& w : work) {
    if (!w.design.feasible) continue;
    filter[w.axis] =
        w.problem.bases.numerator.At(w.design.rho) / w.problem.bases.denominator.At(w.design.eta);
  }
  std::vector<Eigen::ArrayXcd> cf(n);
  for (int l = 0; l < n; ++l) cf[l] = stage.controller[l] * filter[l];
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

  frf::Frf predicted = *e_w;
  predicted.name = "predicted error spectrum e_w = S_w S^-1 e (7.29)";
  frf::ToProto(predicted, result->mutable_predicted_error_spectrum());
  for (int k = 0; k < K; ++k) result->add_interaction_index(stage.interaction[k]);
  for (int l = 0; l < n; ++l) {
    result->add_rms_error_before(SpectrumRms(f, Column(stage.error, l)));
    result->add_rms_error_after(SpectrumRms(f, Column(*e_w, l)));
  }
  result->set_circle_sigma(circle->sigma);
  result->set_circle_radius(circle->radius);
  result->set_loci_distance_before(loci_before->value);
  result->set_loci_distance_after(loci_after->value);
  result->set_loci_distance_after_hz(loci_after->freq_hz);

  bool all_feasible = true;
  std::string explanation;
  std::string report = Format(
      "peak_filter (M ch. 7): %d axis design%s, %d grid points %.4g-%.4g Hz, circle g_m %.3g dB "
      "/ Phi_m %.3g deg (sigma %.4f, r_m %.4f), beta %g, solver %s\n",
      static_cast<int>(work.size()), work.size() == 1 ? "" : "s", K, f[0], f[K - 1],
      cfg.gain_margin_db, cfg.phase_margin_deg, circle->sigma, circle->radius, cfg.beta,
      conic::BackendName(cfg.backend));
  for (size_t i = 0; i < work.size(); ++i) {
    v1::PeakFilterAxis* out = result->mutable_axes(static_cast<int>(i));
    const AxisWork& w = work[i];
    if (Status s =
            AxisToProto(request, stage, cfg, *circle, w, filter[w.axis], *sensitivity_w, out);
        !s.ok()) {
      return s;
    }
    out->set_rms_error_before(result->rms_error_before(w.axis));
    out->set_rms_error_after(result->rms_error_after(w.axis));
    all_feasible = all_feasible && out->feasible();
    if (!w.explanation.empty()) explanation += (explanation.empty() ? "" : "\n") + w.explanation;
    report += AxisReport(*out);
  }
  report += Format(
      "  MIMO characteristic loci, min |1 + lambda_i(P C F)|: %.4f without, %.4f with the "
      "filters (at %.4g Hz)\n",
      loci_before->value, loci_after->value, loci_after->freq_hz);
  if (!request.omit_log()) {
    for (const AxisWork& w : work) {
      if (!w.design.bisection_report.empty())
        report += "  bisection, " + stage.AxisName(w.axis) + ":\n" + w.design.bisection_report;
    }
  }
  result->set_feasible(all_feasible);
  result->set_explanation(explanation);
  result->set_total_time_s(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  report += Format("  total %.1f ms\n", 1e3 * result->total_time_s());
  result->set_report(report);
  return Status::Ok();
}

}  // namespace servotune::peak_filter
