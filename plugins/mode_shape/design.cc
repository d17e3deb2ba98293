// The mode_shape design (mode_shape.h: Design): the request read (request.h), then
//   1. the target modes: given, or the resonances that bring the loci inside the circle;
//   2. per mode, its shape by the genetic search and Nelder-Mead (mode_shape.cc);
//   3. the directional notches tuned together (notches.h);
//   4. the conventional design for comparison, and the loci of every loop;
// and the result assembled (result.h).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "design_state.h"
#include "explanation.h"
#include "mode_shape.h"
#include "notches.h"
#include "request.h"
#include "result.h"
#include "servotune/sdk/decibel.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/text.h"

namespace servotune::mode_shape {
namespace {

// The loop pieces per grid point (H 16 / 20).
struct LoopPieces {
  DirectionalLoop loop;
  std::vector<Eigen::MatrixXcd> h, decoupled, c;  // H, H_d = T_y H T_u (10), C
  Eigen::ArrayXd plant_norm;                      // ||H(j w_k)||_F
  Eigen::VectorXd base_distance;                  // loci distance of H_d C, no notches
};

LoopPieces BuildLoop(const DesignInput& in) {
  const int grid = in.grid();
  LoopPieces pieces;
  DirectionalLoop& loop = pieces.loop;
  loop.r = in.r;
  loop.n_d = in.n_d;
  loop.a.resize(grid);
  loop.b.resize(grid);
  pieces.h.resize(grid);
  pieces.decoupled.resize(grid);
  pieces.c.resize(grid);
  for (int k = 0; k < grid; ++k) {
    pieces.h[k] = in.plant.at(k);
    pieces.c[k] = in.controller.at(k);
    pieces.decoupled[k] = in.t_y * pieces.h[k] * in.t_u;  // H_d (10)
    if (in.side == Side::kInput) {
      loop.a[k] = in.t_y * pieces.h[k];
      loop.b[k] = in.t_u * pieces.c[k];
    } else {
      loop.a[k] = in.t_y.cast<Complex>();
      loop.b[k] = pieces.h[k] * in.t_u * pieces.c[k];
    }
  }
  pieces.plant_norm.resize(grid);
  for (int k = 0; k < grid; ++k) pieces.plant_norm(k) = pieces.h[k].norm();
  ReturnDistance return_distance(in.r);
  pieces.base_distance.resize(grid);
  for (int k = 0; k < grid; ++k) {
    pieces.base_distance(k) = return_distance(pieces.decoupled[k] * pieces.c[k]);
  }
  return pieces;
}

// 1. The target modes when none are given. Resonances: local maxima of ||H(j w_k)||_F that stand
// out of their surroundings (at least 6 dB above the norm 5 % below and 5 % above: a ripple of
// measurement noise does not). Violations: runs of grid points with |1 + lambda| < r, runs less
// than 5 % apart merged. Each run is assigned the strongest resonance within [f_lo / 1.25,
// 1.25 f_hi] (a lightly damped mode's loci loop can leave the circle's side of -1 a little above
// or below its peak); a run without one is explained.
std::vector<double> FindTargets(const DesignInput& in, const LoopPieces& pieces,
                                std::string* explanation) {
  const Eigen::ArrayXd& freq = in.freq_hz();
  const Eigen::ArrayXd& norm = pieces.plant_norm;
  const int grid = in.grid();
  std::vector<int> peaks;
  for (int k = 1; k + 1 < grid; ++k) {
    if (!(norm(k) > norm(k - 1) && norm(k) >= norm(k + 1))) continue;
    const double below = norm(frf::NearestIndex(freq, freq(k) / 1.05));
    const double above = norm(frf::NearestIndex(freq, freq(k) * 1.05));
    if (norm(k) >= 2.0 * std::max(below, above)) peaks.push_back(k);
  }
  std::vector<int> chosen;
  for (int k = 0; k < grid;) {
    if (pieces.base_distance(k) >= in.radius) {
      ++k;
      continue;
    }
    int end = k;
    for (int next = k + 1; next < grid && freq(next) <= freq(end) * 1.05; ++next) {
      if (pieces.base_distance(next) < in.radius) end = next;
    }
    int best = -1;
    for (int p : peaks) {
      if (freq(p) >= freq(k) / 1.25 && freq(p) <= freq(end) * 1.25 &&
          (best < 0 || norm(p) > norm(best))) {
        best = p;
      }
    }
    if (best >= 0) {
      chosen.push_back(best);
    } else {
      *explanation += ExplainNoResonance(freq(k), freq(end));
    }
    k = end + 1;
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<double> targets;
  for (int p : chosen) targets.push_back(freq(p));
  return targets;
}

Status CheckBelowNyquist(const v1::ModeShapeRequest& request, const DesignInput& in,
                         const std::vector<double>& targets) {
  if (in.sample_time_s <= 0.0) return Status::Ok();
  for (size_t i = 0; i < targets.size(); ++i) {
    if (targets[i] >= 0.5 / in.sample_time_s) {
      return InvalidArgument(request.mode_frequencies_hz_size() > 0
                                 ? Indexed("mode_frequencies_hz", static_cast<int>(i))
                                 : std::string("sample_time_s"),
                             Format("%g Hz is not below the Nyquist frequency %g Hz of "
                                    "sample_time_s %g",
                                    targets[i], 0.5 / in.sample_time_s, in.sample_time_s));
    }
  }
  return Status::Ok();
}

// 2. The shape of mode i at `target_hz` (H 21-23), and the resonance its transformation leaves in
// the other columns (rows) of M: on the lines J uses (the background removed when there are
// several), column norms over the lines and the rows.
ModeWork EstimateMode(const DesignInput& in, const LoopPieces& pieces, double target_hz) {
  ModeWork mode;
  mode.target_hz = target_hz;
  mode.lines = SelectLines(in.freq_hz(), pieces.plant_norm, target_hz, in.lines);
  std::vector<Eigen::MatrixXcd> at_lines;
  for (int k : mode.lines.index) at_lines.push_back(pieces.h[k]);
  const ModeShapeCost cost(RemoveBackground(at_lines), in.side);
  mode.estimate = EstimateModeShape(cost, in.options);
  const Eigen::MatrixXd t = Transformation(mode.estimate.shape);
  const std::vector<Eigen::MatrixXcd> resonant = RemoveBackground(at_lines);
  Eigen::ArrayXd column_m = Eigen::ArrayXd::Zero(in.n_d), column_h = Eigen::ArrayXd::Zero(in.n_d);
  for (const Eigen::MatrixXcd& line : resonant) {
    const Eigen::MatrixXcd hk = in.side == Side::kInput ? line : Eigen::MatrixXcd(line.transpose());
    column_m += (hk * t).colwise().squaredNorm().transpose().array();
    column_h += hk.colwise().squaredNorm().transpose().array();
  }
  const double others = column_m.tail(in.n_d - 1).sqrt().maxCoeff();
  mode.other_columns_db = Db(others / std::sqrt(column_m(0)));
  mode.removed_from_other_columns_db = Db(others / column_h.sqrt().maxCoeff());
  return mode;
}

Status EstimateShapes(const DesignInput& in, const std::vector<double>& targets,
                      const plugin::Context& context, LoopPieces* pieces, ModeShapeDesign* design) {
  const int modes = static_cast<int>(targets.size());
  for (int i = 0; i < modes; ++i) {
    if (context.cancelled()) return plugin::Context::Cancelled();
    design->modes.push_back(EstimateMode(in, *pieces, targets[i]));
    const ModeWork& mode = design->modes.back();
    StatusOr<NotchSite> site = MakeNotchSite(mode.lines.peak_hz, in.freq_hz(), in.sample_time_s);
    if (!site.ok()) return site.status().WithFieldPrefix(Format("modes[%d].notch", i));
    design->sites.push_back(std::move(*site));
    pieces->loop.directions.push_back(mode.estimate.shape);
    context.Report(0.5 * (i + 1) / modes, i + 1, mode.estimate.cost,
                   Format("mode %d of %d at %.4g Hz", i + 1, modes, mode.lines.peak_hz));
  }
  return Status::Ok();
}

// 3. and 4. The directional notches, all tuned together, and the conventional design: per
// decoupled loop j, a notch per mode in its channel, tuned on the SISO loop (H_d)_jj N_j C_jj
// (with a diagonal C: the loop seen when the others are open). Active set: where the loop without
// notches comes within 1.5 r of -1, and a band of +-20 % around each mode; the screening adds what
// the whole grid finds violated.
void TuneAll(const DesignInput& in, const LoopPieces& pieces, const std::vector<double>& targets,
             ModeShapeDesign* design) {
  const Eigen::ArrayXd& freq = in.freq_hz();
  const int grid = in.grid(), r = in.r, modes = static_cast<int>(targets.size());
  std::vector<int> active;
  for (int k = 0; k < grid; ++k) {
    bool near_mode = false;
    for (double f : targets) near_mode = near_mode || (freq(k) > f / 1.2 && freq(k) < f * 1.2);
    if (near_mode || pieces.base_distance(k) < 1.5 * in.radius) active.push_back(k);
  }
  ReturnDistance return_distance(r);
  Eigen::MatrixXcd ad(r, in.n_d), l(r, r);
  Eigen::VectorXcd ad_d(r);
  DistanceAt directional = [&](int k, const Complex* n) {
    pieces.loop.LoopAt(k, n, &ad, &ad_d, &l);
    return return_distance(l);
  };
  design->directional = TuneNotches(design->sites, directional, active, grid, in.radius);
  design->conventional.resize(r);
  for (int j = 0; j < r; ++j) {
    DistanceAt siso = [&](int k, const Complex* n) {
      Complex notch = 1.0;
      for (int i = 0; i < modes; ++i) notch *= n[i];
      Complex l_jj = 0.0;
      for (int q = 0; q < r; ++q) {
        l_jj += pieces.decoupled[k](j, q) * (q == j ? notch : Complex(1.0)) * pieces.c[k](q, j);
      }
      return Abs(1.0 + l_jj);
    };
    design->conventional[j] = TuneNotches(design->sites, siso, active, grid, in.radius);
  }
}

// The loops, evaluated through the SDK's loci (independent of the tuner's own distance).
Status EvaluateLoci(const DesignInput& in, const LoopPieces& pieces, ModeShapeDesign* design) {
  const Eigen::ArrayXd& freq = in.freq_hz();
  const int r = in.r, modes = static_cast<int>(design->sites.size());
  const std::vector<NotchSite>& sites = design->sites;
  const TunedNotches& tuned = design->directional;
  frf::Frf before(freq, r, r), after(freq, r, r), conventional_loop(freq, r, r);
  std::vector<Complex> values(modes);
  Eigen::MatrixXcd ad(r, in.n_d), l(r, r);
  Eigen::VectorXcd ad_d(r);
  for (int k = 0; k < in.grid(); ++k) {
    before.set(k, pieces.decoupled[k] * pieces.c[k]);
    for (int i = 0; i < modes; ++i)
      values[i] = sites[i].At(k, tuned.zeta_num[i], tuned.zeta_den[i]);
    pieces.loop.LoopAt(k, values.data(), &ad, &ad_d, &l);
    after.set(k, l);
    Eigen::VectorXcd channel = Eigen::VectorXcd::Ones(r);
    for (int j = 0; j < r; ++j) {
      for (int i = 0; i < modes; ++i) {
        const TunedNotches& own = design->conventional[j];
        channel(j) *= sites[i].At(k, own.zeta_num[i], own.zeta_den[i]);
      }
    }
    conventional_loop.set(k, pieces.decoupled[k] * channel.asDiagonal() * pieces.c[k]);
  }
  auto d_before = mimo::MinimumLociDistance(before);
  auto d_after = mimo::MinimumLociDistance(after);
  auto d_conventional = mimo::MinimumLociDistance(conventional_loop);
  if (!d_before.ok()) return d_before.status();
  if (!d_after.ok()) return d_after.status();
  if (!d_conventional.ok()) return d_conventional.status();
  design->loci_before = *d_before;
  design->loci_after = *d_after;
  design->loci_conventional = *d_conventional;
  return Status::Ok();
}

}  // namespace

Status Design(const v1::ModeShapeRequest& request, v1::ModeShapeResult* result,
              const plugin::Context& context) {
  const Clock::time_point start = Clock::now();
  result->Clear();
  StatusOr<DesignInput> in = ReadRequest(request);
  if (!in.ok()) return in.status();
  LoopPieces pieces = BuildLoop(*in);
  ModeShapeDesign design;
  std::vector<double> targets(request.mode_frequencies_hz().begin(),
                              request.mode_frequencies_hz().end());
  if (targets.empty()) targets = FindTargets(*in, pieces, &design.explanation);
  if (Status s = CheckBelowNyquist(request, *in, targets); !s.ok()) return s;
  if (Status s = EstimateShapes(*in, targets, context, &pieces, &design); !s.ok()) return s;
  if (context.cancelled()) return plugin::Context::Cancelled();
  TuneAll(*in, pieces, targets, &design);
  const int modes = static_cast<int>(targets.size());
  context.Report(0.95, modes + 1, design.directional.min_distance, "notches tuned");
  if (Status s = EvaluateLoci(*in, pieces, &design); !s.ok()) return s;
  design.feasible = design.loci_after.value >= in->radius * (1.0 - 1e-9);
  if (!design.feasible) {
    design.explanation +=
        ExplainInsideCircle(design.loci_after.value, design.loci_after.freq_hz, in->radius);
  }
  if (Status s = AssembleResult(*in, design, start, result); !s.ok()) return s;
  context.Report(1.0, modes + 2, design.loci_after.value, "done");
  return Status::Ok();
}

}  // namespace servotune::mode_shape
