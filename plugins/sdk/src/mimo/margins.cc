#include "servotune/sdk/mimo/margins.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "mimo/check.h"
#include "servotune/v1/common.pb.h"

namespace servotune::mimo {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kDbPerNeper = 20.0 / std::numbers::ln10;

double WrapDeg(double deg) { return deg - 360.0 * std::ceil((deg - 180.0) / 360.0); }

// The index of the largest -180 deg + m 360 deg level at or below phase [rad].
double LevelBelow(double phase) { return std::floor((phase + kPi) / (2.0 * kPi)); }

Status CheckLoop(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop) {
  if (freq_hz.size() < 2)
    return InvalidArgument(
        "freq_hz", "has " + std::to_string(freq_hz.size()) + " points, at least 2 are needed");
  if (loop.size() != freq_hz.size())
    return InvalidArgument("loop", "has " + std::to_string(loop.size()) + " values, the grid has " +
                                       std::to_string(freq_hz.size()) + " points");
  if (Status s = internal::CheckGrid(freq_hz, "freq_hz"); !s.ok()) return s;
  for (Eigen::Index k = 0; k < loop.size(); ++k)
    if (!std::isfinite(loop[k].real()) || !std::isfinite(loop[k].imag()))
      return InvalidArgument("loop[" + std::to_string(k) + "]",
                             internal::AtHz(freq_hz[k]) + "is not finite");
  return Status::Ok();
}

// The delay that turns L(j w_c) onto -1 at a gain crossover of phase margin pm_deg: the lag
// pm_deg, or 360 deg + pm_deg for a negative margin, at w_c = 2 pi f_c [s].
double DelayMargin(double pm_deg, double freq_hz) {
  const double lag_deg = pm_deg >= 0.0 ? pm_deg : pm_deg + 360.0;
  return lag_deg / kDegPerRad / (2.0 * kPi * freq_hz);
}

const Crossing* Worst(const std::vector<Crossing>& crossings) {
  const Crossing* worst = nullptr;
  for (const Crossing& c : crossings)
    if (worst == nullptr || std::abs(c.margin) < std::abs(worst->margin)) worst = &c;
  return worst;
}

// A value for advice text, 4 significant digits.
std::string Rounded(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

// The phase crossover with the smallest margin of one sign: sign > 0 the upper gain margins
// (|L| < 1 there, a gain increase of margin dB reaches -1), sign < 0 the lower ones (|L| > 1,
// a gain decrease of |margin| dB reaches -1; conditional stability).
const Crossing* Nearest(const std::vector<Crossing>& crossings, double sign) {
  const Crossing* nearest = nullptr;
  for (const Crossing& c : crossings)
    if (sign * c.margin > 0.0 &&
        (nearest == nullptr || std::abs(c.margin) < std::abs(nearest->margin)))
      nearest = &c;
  return nearest;
}

}  // namespace

StatusOr<LoopMargins> SisoMargins(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop) {
  if (Status s = CheckLoop(freq_hz, loop); !s.ok()) return s;
  const Eigen::Index points = loop.size();
  const Eigen::ArrayXd log_f = freq_hz.log();
  // log|L| [Np], clamped so an exact zero of L stays finite.
  const Eigen::ArrayXd log_gain = loop.abs().max(std::numeric_limits<double>::min()).log();
  // Phase unwrapped along the grid, starting on the principal branch [rad].
  Eigen::ArrayXd phase(points);
  phase[0] = std::arg(loop[0]);
  for (Eigen::Index k = 1; k < points; ++k) {
    const double step = std::arg(loop[k] / loop[k - 1]);
    phase[k] = phase[k - 1] + (std::isfinite(step) ? step : 0.0);
  }

  LoopMargins m;
  for (Eigen::Index k = 0; k + 1 < points; ++k) {
    const double dx = log_f[k + 1] - log_f[k];
    // Gain crossover: log|L| changes sign.
    if ((log_gain[k] > 0.0) != (log_gain[k + 1] > 0.0)) {
      const double t = log_gain[k] / (log_gain[k] - log_gain[k + 1]);
      const double phase_at = phase[k] + t * (phase[k + 1] - phase[k]);
      const double freq_at = std::exp(log_f[k] + t * dx);
      const double pm_deg = WrapDeg(phase_at * kDegPerRad + 180.0);
      m.gain_crossings.push_back(
          {freq_at, pm_deg, static_cast<int>(k), DelayMargin(pm_deg, freq_at)});
    }
    // Phase crossovers: every level -pi + 2 pi m passed between phase[k] and phase[k+1].
    const double level_k = LevelBelow(phase[k]);
    const double level_next = LevelBelow(phase[k + 1]);
    const double first = std::min(level_k, level_next) + 1.0;
    const double last = std::max(level_k, level_next);
    for (double level = first; level <= last; level += 1.0) {
      const double crossing_phase = -kPi + 2.0 * kPi * level;
      const double t = (crossing_phase - phase[k]) / (phase[k + 1] - phase[k]);
      const double log_gain_at = log_gain[k] + t * (log_gain[k + 1] - log_gain[k]);
      m.phase_crossings.push_back(
          {std::exp(log_f[k] + t * dx), -kDbPerNeper * log_gain_at, static_cast<int>(k), 0.0});
    }
  }
  // Two levels in one interval come out in level order; keep the list in frequency order.
  std::stable_sort(m.phase_crossings.begin(), m.phase_crossings.end(),
                   [](const Crossing& a, const Crossing& b) { return a.freq_hz < b.freq_hz; });
  if (const Crossing* worst = Worst(m.phase_crossings)) {
    m.gain_margin_db = worst->margin;
    m.phase_crossover_hz = worst->freq_hz;
  }
  if (const Crossing* upper = Nearest(m.phase_crossings, +1.0)) {
    m.upper_gain_margin_db = upper->margin;
    m.upper_phase_crossover_hz = upper->freq_hz;
  }
  if (const Crossing* lower = Nearest(m.phase_crossings, -1.0)) {
    m.lower_gain_margin_db = -lower->margin;
    m.lower_phase_crossover_hz = lower->freq_hz;
  }
  if (const Crossing* worst = Worst(m.gain_crossings)) {
    m.phase_margin_deg = worst->margin;
    m.gain_crossover_hz = worst->freq_hz;
  }
  for (const Crossing& c : m.gain_crossings) {
    if (c.delay_margin_s < m.delay_margin_s) {
      m.delay_margin_s = c.delay_margin_s;
      m.delay_margin_hz = c.freq_hz;
    }
  }
  Eigen::Index at = 0;
  m.modulus_margin = (loop + 1.0).abs().minCoeff(&at);
  m.modulus_margin_hz = freq_hz[at];
  m.peak_sensitivity_db = -20.0 * std::log10(m.modulus_margin);
  return m;
}

StatusOr<LoopMargins> SisoMargins(const frf::Frf& loop, int l) {
  if (Status s = internal::CheckSquare(loop, "loop", 2); !s.ok()) return s;
  if (l < 0 || l >= loop.outputs)
    return InvalidArgument("l", std::to_string(l) + " is not a loop of the " +
                                    std::to_string(loop.outputs) + " x " +
                                    std::to_string(loop.inputs) + " loop");
  auto margins = SisoMargins(loop.freq_hz, loop.entry(l, l));
  if (!margins.ok()) return margins.status().WithFieldPrefix("loop");
  return margins;
}

void ToProto(const LoopMargins& margins, servotune::v1::Margins* proto) {
  proto->set_gain_margin_db(margins.gain_margin_db);
  proto->set_phase_crossover_hz(margins.phase_crossover_hz);
  proto->set_phase_margin_deg(margins.phase_margin_deg);
  proto->set_gain_crossover_hz(margins.gain_crossings.empty() ? 0.0
                                                              : margins.gain_crossings[0].freq_hz);
  proto->set_modulus_margin(margins.modulus_margin);
  proto->set_modulus_margin_hz(margins.modulus_margin_hz);
  proto->set_peak_sensitivity_db(margins.peak_sensitivity_db);
}

StatusOr<MarginCircle> MarginCircleFrom(double gain_margin_db, double phase_margin_deg) {
  if (!std::isfinite(gain_margin_db) || gain_margin_db <= 0.0)
    return InvalidArgument("gain_margin_db",
                           Number(gain_margin_db) + " is not a positive finite dB value");
  if (!std::isfinite(phase_margin_deg) || phase_margin_deg <= 0.0 || phase_margin_deg >= 90.0)
    return InvalidArgument("phase_margin_deg", Number(phase_margin_deg) + " is not in (0, 90) deg");
  const double g = std::pow(10.0, gain_margin_db / 20.0);
  const double cos_phi = std::cos(phase_margin_deg / kDegPerRad);
  const double denominator = 2.0 * g * (g * cos_phi - 1.0);
  if (!(denominator > 0.0)) {
    // The circle exists for g_m > 1 / cos(Phi_m): raise g_m above that, or lower Phi_m below
    // acos(1 / g_m) (a larger g_m only moves -1/g_m towards 0, which needs a larger circle).
    const double gain_needed_db = -20.0 * std::log10(cos_phi);
    const double phase_allowed_deg = std::acos(1.0 / g) * kDegPerRad;
    return InvalidArgument("phase_margin_deg",
                           Number(phase_margin_deg) + " deg with " + Number(gain_margin_db) +
                               " dB gives g_m cos(Phi_m) <= 1: no circle meets both margins "
                               "(7.14-7.15); raise gain_margin_db above " +
                               Rounded(gain_needed_db) + " dB or lower phase_margin_deg below " +
                               Rounded(phase_allowed_deg) + " deg");
  }
  MarginCircle circle;
  circle.sigma = (g * g - 1.0) / denominator;                                         // (7.14)
  circle.radius = ((g - 1.0) * (g - 1.0) + 2.0 * g * (1.0 - cos_phi)) / denominator;  // (7.15)
  return circle;
}

StatusOr<GridMinimum> CircleDistance(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop,
                                     const MarginCircle& circle) {
  if (loop.size() != freq_hz.size())
    return InvalidArgument("loop", "has " + std::to_string(loop.size()) + " values, the grid has " +
                                       std::to_string(freq_hz.size()) + " points");
  GridMinimum best;
  if (loop.size() == 0) return best;
  Eigen::Index at = 0;
  // (7.20): r_m - |L + sigma| <= 0 at every point
  best.value = (loop + circle.sigma).abs().minCoeff(&at) - circle.radius;
  best.freq_hz = freq_hz[at];
  best.index = static_cast<int>(at);
  best.channel = 0;
  return best;
}

}  // namespace servotune::mimo
