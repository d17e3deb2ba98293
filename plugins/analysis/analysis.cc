// The analysis plugin's method (analysis.h): the request read with its defaults (defaults.h), the
// per-loop margins, the RGA, the characteristic loci with the Nyquist test, the decoupling, and
// the report and DesignOutcome.
#include "analysis.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "defaults.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/matrix_proto.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/decoupling.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/mimo/rga.h"
#include "servotune/sdk/text.h"

namespace servotune::analysis {
namespace {

struct Settings {
  double radius, gm_db, pm_deg;
};

// sum |offdiag| / sum |diag|: how far from diagonal a square matrix is.
double OffDiagonalRatio(const Eigen::MatrixXcd& m) {
  const double diag = m.diagonal().cwiseAbs().sum();
  const double all = m.cwiseAbs().sum();
  return diag > 0 ? (all - diag) / diag : std::numeric_limits<double>::infinity();
}

std::string FormatDb(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return Format("%.2f", v);
}

// The plant and controller, checked against each other.
Status CheckLoop(const frf::Frf& p, const frf::Frf& c) {
  if (p.outputs != p.inputs) {
    return InvalidArgument("plant.inputs", std::to_string(p.outputs) + " outputs x " +
                                               std::to_string(p.inputs) +
                                               " inputs: the analysis needs a square plant");
  }
  if (c.outputs != p.inputs || c.inputs != p.outputs) {
    return InvalidArgument("controller.outputs",
                           "the controller is " + std::to_string(c.outputs) + " x " +
                               std::to_string(c.inputs) + ", the plant needs " +
                               std::to_string(p.inputs) + " x " + std::to_string(p.outputs));
  }
  if (Status s = frf::SameGrid(p, c, "plant", "controller"); !s.ok()) return s;
  if (p.points() < 2) return InvalidArgument("plant.freq_hz", "needs at least 2 grid points");
  return Status::Ok();
}

StatusOr<Settings> ReadSettings(const v1::AnalysisRequest& request) {
  const RequestDefaults& d = kDefaults;
  const char* requirement = "must be finite and positive";
  auto positive = [](double v) { return v > 0; };
  auto radius = CheckedOrDefault(request.circle_radius(), d.circle_radius, requirement, positive);
  if (!radius.ok()) return radius.status();
  auto gm = CheckedOrDefault(request.gain_margin_db(), d.gain_margin_db, requirement, positive);
  if (!gm.ok()) return gm.status();
  auto pm = CheckedOrDefault(request.phase_margin_deg(), d.phase_margin_deg, requirement, positive);
  if (!pm.ok()) return pm.status();
  const double f0 = request.decoupling_frequency_hz();  // 0: no decoupling
  if (!std::isfinite(f0) || f0 < 0) {
    return InvalidArgument("decoupling_frequency_hz", Number(f0) + " " + requirement);
  }
  return Settings{*radius, *gm, *pm};
}

// Per loop l the margins of L_ll, the circle distance, the interaction around its crossover and
// the Gershgorin clearance; crossovers_hz gets each loop's first gain crossover (0: none).
Status LoopsToProto(const frf::Frf& p, const frf::Frf& c, const frf::Frf& loop,
                    const Eigen::ArrayXd& interaction, const mimo::MarginCircle& circle,
                    bool spectra, std::vector<double>* crossovers_hz, v1::AnalysisResult* result) {
  const int n = p.outputs;
  auto radii = mimo::GeneralizedGershgorinRadius(p, c);
  if (!radii.ok()) return radii.status();
  auto diagonal = mimo::DiagonalLoopGain(p, c);
  if (!diagonal.ok()) return diagonal.status();
  for (int l = 0; l < n; ++l) {
    auto margins = mimo::SisoMargins(loop, l);
    if (!margins.ok()) return margins.status();
    v1::LoopAnalysis* la = result->add_loops();
    la->set_loop(static_cast<uint32_t>(l));
    if (static_cast<int>(p.output_names.size()) == n) la->set_name(p.output_names[l]);
    mimo::ToProto(*margins, la->mutable_margins());
    for (const auto& x : margins->gain_crossings) {
      la->add_gain_crossovers_hz(x.freq_hz);
      la->add_phase_margins_deg(x.margin);
    }
    for (const auto& x : margins->phase_crossings) {
      la->add_phase_crossovers_hz(x.freq_hz);
      la->add_gain_margins_db(x.margin);
    }
    auto distance = mimo::CircleDistance(p.freq_hz, loop.entry(l, l), circle);
    if (!distance.ok()) return distance.status();
    la->set_circle_distance(distance->value);
    la->set_circle_distance_hz(distance->freq_hz);
    la->mutable_margins()->set_circle_distance(distance->value);

    // Interaction around the crossover, where the thesis uses the Gershgorin bands (M 7.3).
    const double fc = margins->gain_crossings.empty() ? 0.0 : margins->gain_crossings[0].freq_hz;
    crossovers_hz->push_back(fc);
    double max_lambda = 0.0;
    for (int k = 0; k < p.points(); ++k) {
      if (fc > 0 && p.freq_hz(k) >= fc / 2 && p.freq_hz(k) < 2 * fc) {
        max_lambda = std::max(max_lambda, interaction(k));
      }
    }
    la->set_max_interaction_index(max_lambda);
    Eigen::ArrayXXcd dl = diagonal->col(l);
    Eigen::ArrayXXd rl = radii->col(l);
    auto clearance = mimo::GershgorinClearance(p.freq_hz, dl, rl);
    if (!clearance.ok()) return clearance.status();
    la->set_gershgorin_clearance(clearance->value);
    la->set_gershgorin_clearance_hz(clearance->freq_hz);
    if (spectra) {
      for (int k = 0; k < p.points(); ++k) la->add_gershgorin_radius((*radii)(k, l));
    }
  }
  return Status::Ok();
}

// The RGA at the requested frequencies, or at the first grid point and each loop's crossover.
Status RgaToProto(const v1::AnalysisRequest& request, const frf::Frf& p,
                  const std::vector<double>& crossovers_hz, v1::AnalysisResult* result) {
  std::vector<double> rga_hz(request.rga_frequencies_hz().begin(),
                             request.rga_frequencies_hz().end());
  if (rga_hz.empty()) {
    rga_hz.push_back(p.freq_hz(0));
    for (double fc : crossovers_hz)
      if (fc > 0) rga_hz.push_back(fc);
  }
  for (size_t i = 0; i < rga_hz.size(); ++i) {
    const std::string field = Indexed("rga_frequencies_hz", static_cast<int>(i));
    Eigen::ArrayXd at(1);
    at(0) = rga_hz[i];
    if (!std::isfinite(rga_hz[i]) || rga_hz[i] < p.freq_hz(0) ||
        rga_hz[i] > p.freq_hz(p.points() - 1)) {
      return InvalidArgument(field, std::to_string(rga_hz[i]) + " Hz is outside the grid [" +
                                        std::to_string(p.freq_hz(0)) + ", " +
                                        std::to_string(p.freq_hz(p.points() - 1)) + "] Hz");
    }
    auto pf = frf::Interpolate(p, at);
    if (!pf.ok()) return pf.status().WithFieldPrefix(field);
    auto rga = mimo::RelativeGainArray(pf->at(0), field);
    if (!rga.ok()) return rga.status();
    v1::RgaAtFrequency* r = result->add_rga();
    r->set_frequency_hz(rga_hz[i]);
    MatrixToProto(*rga, r->mutable_rga());
    r->set_rga_number(mimo::RgaNumber(*rga));
  }
  return Status::Ok();
}

// Characteristic loci of L = P C and the generalized Nyquist test.
Status LociToProto(const v1::AnalysisRequest& request, const frf::Frf& loop, double radius,
                   bool spectra, v1::AnalysisResult* result) {
  const int n = loop.outputs;
  auto loci = mimo::TrackCharacteristicLoci(loop);
  if (!loci.ok()) return loci.status();
  mimo::GridMinimum closest = mimo::LociDistanceToPoint(*loci);
  v1::CharacteristicLoci* lp = result->mutable_loci();
  lp->set_count(static_cast<uint32_t>(n));
  if (spectra) {
    for (int k = 0; k < loop.points(); ++k) {
      for (int i = 0; i < n; ++i) {
        lp->add_re(loci->eigenvalues(k, i).real());
        lp->add_im(loci->eigenvalues(k, i).imag());
      }
    }
  }
  lp->set_min_distance_to_minus_one(closest.value);
  lp->set_min_distance_hz(closest.freq_hz);
  lp->set_min_distance_locus(static_cast<uint32_t>(std::max(closest.channel, 0)));
  lp->set_circle_radius(radius);
  lp->set_outside_circle(closest.value >= radius);
  mimo::NyquistOptions nyquist_options;
  nyquist_options.open_loop_unstable_poles = request.open_loop_unstable_poles();
  auto nyquist = mimo::NyquistStability(loop, nyquist_options);
  if (!nyquist.ok()) return nyquist.status();
  lp->set_encirclements(nyquist->encirclements);
  result->set_nyquist_stable(nyquist->stable);
  result->set_poles_at_origin(nyquist->poles_at_origin);
  return Status::Ok();
}

Status DecouplingToProto(double f0_hz, const frf::Frf& p, v1::AnalysisResult* result) {
  auto dec = mimo::StaticRealDecoupling(p, f0_hz);
  if (!dec.ok()) return dec.status().WithFieldPrefix("decoupling_frequency_hz");
  v1::Decoupling* d = result->mutable_decoupling();
  d->set_frequency_hz(dec->freq_hz);
  MatrixToProto(dec->t_u, d->mutable_t_u());
  MatrixToProto(dec->t_y, d->mutable_t_y());
  d->set_offdiagonal_ratio_before(OffDiagonalRatio(p.at(dec->index)));
  d->set_offdiagonal_ratio_after(OffDiagonalRatio(dec->decoupled));
  return Status::Ok();
}

// The summary a person reads.
std::string Report(const Settings& settings, const v1::AnalysisResult& result) {
  std::ostringstream os;
  os << "loop  f_c[Hz]  PM@f_c[deg]  worst PM[deg] @ Hz   GM[dB] @ Hz        modulus @ Hz     "
        "circle("
     << settings.gm_db << " dB, " << settings.pm_deg
     << " deg) @ Hz  lambda(f_c/2..2f_c)  Gershgorin @ Hz\n";
  for (const auto& la : result.loops()) {
    const auto& m = la.margins();
    const double fc = la.gain_crossovers_hz_size() > 0 ? la.gain_crossovers_hz(0) : 0.0;
    const double pm_fc = la.phase_margins_deg_size() > 0 ? la.phase_margins_deg(0)
                                                         : std::numeric_limits<double>::infinity();
    double worst_pm_hz = 0.0;  // where the worst phase margin (m.phase_margin_deg) is
    for (int i = 0; i < la.phase_margins_deg_size(); ++i) {
      if (la.phase_margins_deg(i) == m.phase_margin_deg()) worst_pm_hz = la.gain_crossovers_hz(i);
    }
    os << Format(
        "%-4s  %7.2f  %11s  %7s @ %7.2f  %6s @ %7.2f  %6.3f @ %7.2f  %+8.3f @ %7.2f         "
        "%8.3f       %+7.3f @ %.2f\n",
        la.name().empty() ? std::to_string(la.loop() + 1).c_str() : la.name().c_str(), fc,
        FormatDb(pm_fc).c_str(), FormatDb(m.phase_margin_deg()).c_str(), worst_pm_hz,
        FormatDb(m.gain_margin_db()).c_str(), m.phase_crossover_hz(), m.modulus_margin(),
        m.modulus_margin_hz(), la.circle_distance(), la.circle_distance_hz(),
        la.max_interaction_index(), la.gershgorin_clearance(), la.gershgorin_clearance_hz());
  }
  for (const auto& r : result.rga()) {
    os << Format("RGA at %.2f Hz: |diag| =", r.frequency_hz());
    for (uint32_t i = 0; i < r.rga().rows(); ++i) {
      const int idx = static_cast<int>(i * r.rga().cols() + i);
      os << Format(" %.3f", std::hypot(r.rga().re(idx), r.rga().im(idx)));
    }
    os << Format(", RGA number %.3f\n", r.rga_number());
  }
  const v1::CharacteristicLoci& lp = result.loci();
  os << Format(
      "characteristic loci: min |1 + lambda| = %.3f at %.2f Hz (locus %u): %s the %.2f circle\n",
      lp.min_distance_to_minus_one(), lp.min_distance_hz(), lp.min_distance_locus() + 1,
      lp.outside_circle() ? "outside" : "INSIDE", settings.radius);
  os << Format("generalized Nyquist: %d encirclements of -1, %d integrators, closed loop %s\n",
               lp.encirclements(), result.poles_at_origin(),
               result.nyquist_stable() ? "stable" : "UNSTABLE");
  if (result.has_decoupling()) {
    os << Format("static decoupling at %.2f Hz: off-diagonal ratio %.3f -> %.3f\n",
                 result.decoupling().frequency_hz(), result.decoupling().offdiagonal_ratio_before(),
                 result.decoupling().offdiagonal_ratio_after());
  }
  return os.str();
}

// An analysis has no design to fail: feasible, the report, and the margins as they are (after
// only; nothing was designed, so no before).
void FillOutcome(const Settings& settings, v1::AnalysisResult* result) {
  v1::DesignOutcome* outcome = result->mutable_outcome();
  outcome->set_feasible(true);
  outcome->set_report(Report(settings, *result));
  for (const v1::LoopAnalysis& la : result->loops()) {
    const std::string scope = la.name().empty() ? std::to_string(la.loop() + 1) : la.name();
    AddMetric(outcome, "gain_margin", "dB", kNoBefore, la.margins().gain_margin_db(),
              v1::Metric::HIGHER, scope);
    AddMetric(outcome, "phase_margin", "deg", kNoBefore, la.margins().phase_margin_deg(),
              v1::Metric::HIGHER, scope);
    AddMetric(outcome, "modulus_margin", "", kNoBefore, la.margins().modulus_margin(),
              v1::Metric::HIGHER, scope);
  }
  AddMetric(outcome, "loci_distance", "", kNoBefore, result->loci().min_distance_to_minus_one(),
            v1::Metric::HIGHER);
}

}  // namespace

Status Analyze(const v1::AnalysisRequest& request, v1::AnalysisResult* result) {
  if (!request.has_plant()) return InvalidArgument("plant", "is missing");
  if (!request.has_controller()) return InvalidArgument("controller", "is missing");
  auto plant = frf::FromProto(request.plant());
  if (!plant.ok()) return plant.status().WithFieldPrefix("plant");
  auto controller = frf::FromProto(request.controller());
  if (!controller.ok()) return controller.status().WithFieldPrefix("controller");
  const frf::Frf& p = *plant;
  const frf::Frf& c = *controller;
  if (Status s = CheckLoop(p, c); !s.ok()) return s;
  StatusOr<Settings> settings = ReadSettings(request);
  if (!settings.ok()) return settings.status();
  auto circle = mimo::MarginCircleFrom(settings->gm_db, settings->pm_deg);
  if (!circle.ok()) return circle.status();  // names gain_margin_db or phase_margin_deg itself

  const bool spectra = !request.omit_spectra();
  auto loop = mimo::LoopGain(p, c);
  if (!loop.ok()) return loop.status();
  auto interaction = mimo::InteractionIndex(p);
  if (!interaction.ok()) return interaction.status().WithFieldPrefix("plant");

  result->Clear();
  for (int k = 0; k < p.points(); ++k) result->add_freq_hz(p.freq_hz(k));
  result->set_circle_sigma(circle->sigma);
  result->set_circle_radius(circle->radius);
  if (spectra) {
    for (int k = 0; k < p.points(); ++k) result->add_interaction_index((*interaction)(k));
  }
  std::vector<double> crossovers_hz;
  if (Status s = LoopsToProto(p, c, *loop, *interaction, *circle, spectra, &crossovers_hz, result);
      !s.ok()) {
    return s;
  }
  if (Status s = RgaToProto(request, p, crossovers_hz, result); !s.ok()) return s;
  if (Status s = LociToProto(request, *loop, settings->radius, spectra, result); !s.ok()) return s;
  if (request.decoupling_frequency_hz() > 0) {
    if (Status s = DecouplingToProto(request.decoupling_frequency_hz(), p, result); !s.ok()) {
      return s;
    }
  }
  FillOutcome(*settings, result);
  return {};
}

}  // namespace servotune::analysis
