// Reading and validating a PeakFilterRequest (request.h).
#include "request.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "defaults.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/solver_summary_proto.h"
#include "servotune/sdk/text.h"

namespace servotune::peak_filter {
namespace {

// A "clear peak" (default axes): the largest local maximum of |e_l| at least this many times the
// median of |e_l| over [f / 2, 2 f] (6 dB).
constexpr double kClearPeakRatio = 2.0;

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

}  // namespace

StatusOr<Settings> ReadSettings(const v1::PeakFilterRequest& r) {
  const RequestDefaults& d = kDefaults;
  Settings s;
  auto positive = [](double v) { return v > 0; };
  auto gm = CheckedOrDefault(r.gain_margin_db(), d.gain_margin_db, "is not positive", positive);
  if (!gm.ok()) return gm.status();
  s.gain_margin_db = *gm;
  auto pm = CheckedOrDefault(r.phase_margin_deg(), d.phase_margin_deg, "is not in (0, 90) deg",
                             [](double v) { return v > 0 && v < 90; });
  if (!pm.ok()) return pm.status();
  s.phase_margin_deg = *pm;
  auto beta = CheckedOrDefault(r.beta(), d.beta, "is not greater than 1 (7.22)",
                               [](double v) { return v > 1; });
  if (!beta.ok()) return beta.status();
  s.beta = *beta;
  auto amin = CheckedOrDefault(r.alpha_min(), d.alpha_min, "is not positive", positive);
  if (!amin.ok()) return amin.status();
  s.alpha_min = *amin;
  auto amax = CheckedOrDefault(r.alpha_max(), d.alpha_max, "is not positive", positive);
  if (!amax.ok()) return amax.status();
  s.alpha_max = *amax;
  if (s.alpha_max < s.alpha_min) {
    return InvalidArgument("alpha_max",
                           Number(s.alpha_max) + " is less than alpha_min " + Number(s.alpha_min));
  }
  auto tol = CheckedOrDefault(r.tolerance(), d.tolerance, "is not greater than 1",
                              [](double v) { return v > 1; });
  if (!tol.ok()) return tol.status();
  s.tolerance = *tol;
  auto rho = CheckedOrDefault(r.rho_init(), d.rho_init, "is not in (0, 1] (7.22)",
                              [](double v) { return v > 0 && v <= 1; });
  if (!rho.ok()) return rho.status();
  s.rho_init = *rho;
  auto eta = CheckedOrDefault(r.eta_init(), d.eta_init, "is not positive", positive);
  if (!eta.ok()) return eta.status();
  s.eta_init = *eta;
  if (s.beta * s.eta_init > s.rho_init) {
    return InvalidArgument(
        "eta_init", Number(s.eta_init) + Format(": beta * eta_init = %.6g exceeds rho_init %.6g "
                                                "(7.22: beta eta <= rho)",
                                                s.beta * s.eta_init, s.rho_init));
  }
  s.band_lower = d.band_lower.value;
  s.band_upper = d.band_upper.value;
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
  auto backend = conic::BackendFromProto(OrDefault(r.backend(), d.backend), "backend");
  if (!backend.ok()) return backend.status();
  s.backend = *backend;
  s.sample_time_s = r.sample_time_s();
  if (!std::isfinite(s.sample_time_s) || s.sample_time_s < 0) {
    return InvalidArgument("sample_time_s", Number(s.sample_time_s) + " is not >= 0");
  }
  return s;
}

Status CheckNyquist(double sample_time_s, const Eigen::ArrayXd& freq_hz) {
  if (sample_time_s > 0 && freq_hz[freq_hz.size() - 1] >= 0.5 / sample_time_s) {
    return InvalidArgument(
        "sample_time_s",
        Number(sample_time_s) +
            Format(" s: the Nyquist frequency %.6g Hz is not above the grid's last %.6g Hz",
                   0.5 / sample_time_s, freq_hz[freq_hz.size() - 1]));
  }
  return Status::Ok();
}

std::string StageData::AxisName(int l) const {
  return static_cast<int>(plant.output_names.size()) > l && !plant.output_names[l].empty()
             ? plant.output_names[l]
             : Format("axis %d", l);
}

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
      selection.peak_index[l] = frf::NearestIndex(f, given);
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

}  // namespace servotune::peak_filter
