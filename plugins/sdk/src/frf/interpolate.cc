// Interpolation of an FRF onto another grid: log-magnitude and unwrapped phase, each linear in
// log-frequency between the two neighbouring data points. With x = ln f and
// t = (x - x_lo) / (x_hi - x_lo):
//   ln|H|(x) = (1 - t) ln|H_lo| + t ln|H_hi|,   arg H(x) = (1 - t) phi_lo + t phi_hi,
// phi the phase unwrapped along the data grid (consecutive steps taken in [-pi, pi]).
#include <cmath>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/text.h"

namespace servotune::frf {
namespace {

// Where each new point falls on the data grid: between lo and hi = lo + 1 at fraction t of the
// log-frequency step, or on a data point (t = 0, hi = lo).
struct Bracket {
  std::vector<int> lo, hi;
  Eigen::ArrayXd t;
  std::vector<int> exact;  // new points that coincide with a data point
};

StatusOr<Bracket> BracketPoints(const Eigen::ArrayXd& f, const Eigen::ArrayXd& g) {
  // A new point this close (relative) outside the data grid is taken as the end point: grids
  // computed separately (logspace in two programs) differ in the last bits.
  constexpr double kEndTolerance = 1e-9;
  const int points = static_cast<int>(f.size());
  const int m = static_cast<int>(g.size());
  const double first = f[0], last = f[points - 1];
  Bracket b;
  b.lo.resize(m);
  b.hi.resize(m);
  b.t = Eigen::ArrayXd::Zero(m);
  int k = 0;
  for (int j = 0; j < m; ++j) {
    const double x = g[j];
    if (x < first * (1.0 - kEndTolerance) || x > last * (1.0 + kEndTolerance))
      return InvalidArgument("freq_hz[" + std::to_string(j) + "]",
                             Number(x) + " is outside the data grid [" + Number(first) + ", " +
                                 Number(last) + "] Hz (no extrapolation)");
    if (x <= first || x >= last) {
      b.lo[j] = b.hi[j] = x <= first ? 0 : points - 1;
      b.exact.push_back(j);
      continue;
    }
    while (f[k + 1] <= x) ++k;  // g is increasing, so k only moves forward
    b.lo[j] = k;
    b.hi[j] = k + 1;
    if (x == f[k]) {
      b.hi[j] = k;
      b.exact.push_back(j);
    } else {
      b.t[j] = (std::log(x) - std::log(f[k])) / (std::log(f[k + 1]) - std::log(f[k]));
    }
  }
  return b;
}

// The phase of h, unwrapped along the grid.
Eigen::ArrayXd UnwrappedPhase(const Eigen::Ref<const Eigen::ArrayXcd>& h) {
  const Eigen::ArrayXd wrapped = h.arg();
  Eigen::ArrayXd phase(wrapped.size());
  phase[0] = wrapped[0];
  for (Eigen::Index k = 1; k < wrapped.size(); ++k)
    phase[k] = phase[k - 1] + std::remainder(wrapped[k] - wrapped[k - 1], 2.0 * EIGEN_PI);
  return phase;
}

}  // namespace

StatusOr<Frf> Interpolate(const Frf& frf, const Eigen::ArrayXd& new_freq_hz) {
  if (Status s = Validate(frf); !s.ok()) return s;
  if (Status s = ValidateGrid(new_freq_hz); !s.ok()) return s;
  StatusOr<Bracket> bracket = BracketPoints(frf.freq_hz, new_freq_hz);
  if (!bracket.ok()) return bracket.status();
  const Bracket& b = *bracket;
  const Eigen::ArrayXd one_minus_t = 1.0 - b.t;

  Frf out(new_freq_hz, frf.outputs, frf.inputs);
  out.sample_time_s = frf.sample_time_s;
  out.output_names = frf.output_names;
  out.input_names = frf.input_names;
  out.name = frf.name;
  for (Eigen::Index c = 0; c < frf.values.cols(); ++c) {
    const auto h = frf.values.col(c);
    // ln 0 = -inf gives 0 between a zero and anything: the only sensible log-magnitude answer.
    const Eigen::ArrayXd log_magnitude = h.abs().log();
    const Eigen::ArrayXd phase = UnwrappedPhase(h);
    const Eigen::ArrayXd magnitude =
        (one_minus_t * log_magnitude(b.lo) + b.t * log_magnitude(b.hi)).exp();
    const Eigen::ArrayXd angle = one_minus_t * phase(b.lo) + b.t * phase(b.hi);
    auto dst = out.values.col(c);
    dst.real() = magnitude * angle.cos();
    dst.imag() = magnitude * angle.sin();
    for (int j : b.exact) dst[j] = h[b.lo[j]];  // bit-exact on data points (and no 0 * -inf)
  }
  if (frf.coherence.size() > 0) {
    out.coherence.resize(out.points(), frf.coherence.cols());
    for (Eigen::Index c = 0; c < frf.coherence.cols(); ++c) {
      const Eigen::ArrayXd coherence = frf.coherence.col(c);
      out.coherence.col(c) = one_minus_t * coherence(b.lo) + b.t * coherence(b.hi);
    }
  }
  return out;
}

}  // namespace servotune::frf
