// Stability margins of a SISO loop L read from its FRF on a grid f_k [Hz], as MATLAB's allmargin
// lists them (every gain crossover with its phase and delay margin, every phase crossover with its
// gain margin), the upper and lower gain margins, and the circle condition of M 7.14-7.15 that
// puts a gain and a phase margin into one circle on the Nyquist plane.
//
// Crossings are found between grid points f_k, f_k+1 and interpolated linearly in log f: a gain
// crossover where |L| [dB] crosses 0, the phase [deg] at it interpolated the same way; a phase
// crossover where the unwrapped phase [deg] crosses -180 + m 360, the gain [dB] at it likewise.
// With h = ln(f_k+1 / f_k) the error is about h^2/8 times the second derivative of dB (deg) in
// ln f: ~1e-5 on 1000 points a decade for a smooth loop, less than a measured FRF's noise; a test
// that compares with an analytic root finder to 1e-6 needs ~10 000 points a decade (see
// tests/analysis/analysis_margins_test.cc). Without a crossing of a kind its margin is +inf.
//
// The same functions read the margins of a characteristic locus (loci.h: LociMargins), which is
// a curve on the Nyquist plane like any SISO loop.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/grid_minimum.h"
#include "servotune/sdk/status.h"

namespace servotune::v1 {
class Margins;
}

namespace servotune::mimo {

struct Crossing {
  double freq_hz = 0.0;  // interpolated crossing frequency [Hz]
  double margin = 0.0;   // gain margin [dB] at a phase crossover, phase margin [deg] at a gain one
  int index = 0;         // the crossing lies in [f_index, f_index+1]
  // At a gain crossover (0 at a phase crossover): the delay margin, the smallest added delay
  // tau >= 0 that turns L(j w_c) onto -1, tau = (PM mod 360 deg) / w_c [s] (as allmargin: a
  // negative PM needs the lag 360 deg + PM).
  double delay_margin_s = 0.0;
};

struct LoopMargins {
  // Phase crossovers: gain margin = -20 log10 |L| [dB] (negative where |L| > 1 there).
  std::vector<Crossing> phase_crossings;
  // Gain crossovers: phase margin = 180 deg + arg L, wrapped to (-180, 180] [deg].
  std::vector<Crossing> gain_crossings;
  // The worst of each: the crossing with the smallest |margin|; +inf and 0 Hz without crossings.
  double gain_margin_db = std::numeric_limits<double>::infinity();
  double phase_crossover_hz = 0.0;
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double gain_crossover_hz = 0.0;  // of the worst phase margin
  // The same phase crossovers split by the side of -1 they guard, both as positive dB (+inf and
  // 0 Hz without such a crossing): upper = -20 log10 |L| at the crossover with |L| < 1 closest to
  // 1 (the gain may rise that much), lower = 20 log10 |L| at the one with |L| > 1 closest to 1
  // (the gain may fall that much: a finite lower margin means conditional stability).
  double upper_gain_margin_db = std::numeric_limits<double>::infinity();
  double upper_phase_crossover_hz = 0.0;
  double lower_gain_margin_db = std::numeric_limits<double>::infinity();
  double lower_phase_crossover_hz = 0.0;
  // The smallest delay margin over the gain crossovers [s] and the crossover it belongs to [Hz]
  // (+inf and 0 Hz without a gain crossover).
  double delay_margin_s = std::numeric_limits<double>::infinity();
  double delay_margin_hz = 0.0;
  // Modulus margin min_k |1 + L(j w_k)| (on the grid), where, and max|S| = -20 log10 of it [dB].
  double modulus_margin = std::numeric_limits<double>::infinity();
  double modulus_margin_hz = 0.0;
  double peak_sensitivity_db = -std::numeric_limits<double>::infinity();

  // A gain reduction destabilises: a phase crossover with |L| > 1, so a finite lower gain margin
  // (for a loop that is stable as it is; the margins alone do not say that it is).
  bool ConditionallyStable() const { return std::isfinite(lower_gain_margin_db); }
};

// Margins of the SISO loop `loop` (K values) on the grid freq_hz (K >= 2, positive, increasing).
StatusOr<LoopMargins> SisoMargins(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop);
// Margins of loop entry (l, l) of a square loop FRF (for a decentralised loop, L_ll = P_ll C_ll).
StatusOr<LoopMargins> SisoMargins(const frf::Frf& loop, int l = 0);

// Fills the shared proto (common.proto): the worst margins; gain_crossover_hz is the first gain
// crossover as the proto documents; circle_distance is left untouched.
void ToProto(const LoopMargins& margins, servotune::v1::Margins* proto);

// (7.14)-(7.15): the circle with centre (-sigma, 0) and radius r_m through -1/g_m and through the
// point of the unit circle at phase -180 deg + Phi_m. A loop that stays outside it has at least the
// gain margin g_m and the phase margin Phi_m.
struct MarginCircle {
  double sigma = 0.0;   // the centre is -sigma
  double radius = 0.0;  // r_m
};
// gain_margin_db > 0, phase_margin_deg in (0, 90) and g_m cos(Phi_m) > 1 (else the "circle" is a
// half-plane or its complement), with g_m = 10^(gain_margin_db / 20).
StatusOr<MarginCircle> MarginCircleFrom(double gain_margin_db, double phase_margin_deg);

// min_k |L(j w_k) + sigma| - r_m and where: negative when L enters the circle (7.20).
StatusOr<GridMinimum> CircleDistance(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXcd& loop,
                                     const MarginCircle& circle);

}  // namespace servotune::mimo
