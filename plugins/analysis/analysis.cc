// The analysis plugin's method (analysis.h): the request read with its defaults (defaults.h), the
// per-loop margins, the RGA, the characteristic loci with the Nyquist test, the decoupling, and
// the report and DesignOutcome.
#include "analysis.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "defaults.h"
#include "report.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/decoupling.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/mimo/rga.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/text.h"

namespace servotune::analysis {
namespace {

// allmargin's view of one SISO loop or locus; delays also in samples of sample_time_s (> 0).
void ToProto(const mimo::LoopMargins& m, double sample_time_s, v1::AllMargins* p) {
  const bool sampled = sample_time_s > 0.0;
  for (const mimo::Crossing& c : m.gain_crossings) {
    p->add_gain_crossovers_hz(c.freq_hz);
    p->add_phase_margins_deg(c.margin);
    p->add_delay_margins_s(c.delay_margin_s);
    if (sampled) p->add_delay_margins_samples(c.delay_margin_s / sample_time_s);
  }
  for (const mimo::Crossing& c : m.phase_crossings) {
    p->add_phase_crossovers_hz(c.freq_hz);
    p->add_gain_margins_db(c.margin);
  }
  p->set_upper_gain_margin_db(m.upper_gain_margin_db);
  p->set_upper_phase_crossover_hz(m.upper_phase_crossover_hz);
  p->set_lower_gain_margin_db(m.lower_gain_margin_db);
  p->set_lower_phase_crossover_hz(m.lower_phase_crossover_hz);
  p->set_conditionally_stable(m.ConditionallyStable());
  p->set_phase_margin_deg(m.phase_margin_deg);
  p->set_phase_margin_hz(m.gain_crossover_hz);
  p->set_delay_margin_s(m.delay_margin_s);
  p->set_delay_margin_hz(m.delay_margin_hz);
  p->set_delay_margin_samples(sampled ? m.delay_margin_s / sample_time_s : 0.0);
  p->set_modulus_margin(m.modulus_margin);
  p->set_modulus_margin_hz(m.modulus_margin_hz);
  p->set_sample_time_s(sample_time_s);
}

// sum |offdiag| / sum |diag|: how far from diagonal a square matrix is.
double OffDiagonalRatio(const Eigen::MatrixXcd& m) {
  const double diag = m.diagonal().cwiseAbs().sum();
  const double all = m.cwiseAbs().sum();
  return diag > 0 ? (all - diag) / diag : std::numeric_limits<double>::infinity();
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

// The criteria with their defaults, each given one checked.
StatusOr<Criteria> ReadCriteria(const v1::AnalysisRequest& request) {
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
  return Criteria{*radius, *gm, *pm};
}

// Per loop l the margins of L_ll, the circle distance, the interaction around its crossover and
// the Gershgorin clearance; crossovers_hz gets each loop's first gain crossover (0: none).
// Delay margins are in samples of sample_time_s as well (0: continuous data).
Status LoopsToProto(const frf::Frf& p, const frf::Frf& c, const frf::Frf& loop,
                    const Eigen::ArrayXd& interaction, const mimo::MarginCircle& circle,
                    double sample_time_s, bool spectra, std::vector<double>* crossovers_hz,
                    v1::AnalysisResult* result) {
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
    ToProto(*margins, sample_time_s, la->mutable_all_margins());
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
    WriteComplexMatrix(*rga, r->mutable_rga());
    r->set_rga_number(mimo::RgaNumber(*rga));
  }
  return Status::Ok();
}

// Characteristic loci of L = P C, their margins and the generalized Nyquist test.
Status LociToProto(const v1::AnalysisRequest& request, const frf::Frf& loop, double radius,
                   double sample_time_s, bool spectra, v1::AnalysisResult* result) {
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
  auto locus_margins = mimo::LociMargins(*loci);
  if (!locus_margins.ok()) return locus_margins.status();
  for (const mimo::LoopMargins& m : *locus_margins)
    ToProto(m, sample_time_s, lp->add_locus_margins());
  result->set_nyquist_stable(nyquist->stable);
  result->set_poles_at_origin(nyquist->poles_at_origin);
  return Status::Ok();
}

Status DecouplingToProto(double f0_hz, const frf::Frf& p, v1::AnalysisResult* result) {
  auto dec = mimo::StaticRealDecoupling(p, f0_hz);
  if (!dec.ok()) return dec.status().WithFieldPrefix("decoupling_frequency_hz");
  v1::Decoupling* d = result->mutable_decoupling();
  d->set_frequency_hz(dec->freq_hz);
  WriteRealMatrix(dec->t_u, d->mutable_t_u());
  WriteRealMatrix(dec->t_y, d->mutable_t_y());
  d->set_offdiagonal_ratio_before(OffDiagonalRatio(p.at(dec->index)));
  d->set_offdiagonal_ratio_after(OffDiagonalRatio(dec->decoupled));
  return Status::Ok();
}

// An analysis has no design to fail: feasible, the report, and the margins as they are (after
// only; nothing was designed, so no before).
void FillOutcome(const v1::AnalysisRequest& request, v1::AnalysisResult* result) {
  v1::DesignOutcome* outcome = result->mutable_outcome();
  outcome->set_feasible(true);
  outcome->set_report(AnalysisReport(request, *result));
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

Criteria CriteriaOf(const v1::AnalysisRequest& request) {
  const RequestDefaults& d = kDefaults;
  return {OrDefault(request.circle_radius(), d.circle_radius),
          OrDefault(request.gain_margin_db(), d.gain_margin_db),
          OrDefault(request.phase_margin_deg(), d.phase_margin_deg)};
}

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
  StatusOr<Criteria> criteria = ReadCriteria(request);
  if (!criteria.ok()) return criteria.status();
  auto circle = mimo::MarginCircleFrom(criteria->gain_margin_db, criteria->phase_margin_deg);
  if (!circle.ok()) return circle.status();  // names gain_margin_db or phase_margin_deg itself

  const bool spectra = !request.omit_spectra();
  // Delay margins in samples of the controller's clock (the plant's when the controller FRF is
  // continuous); 0: continuous data, delays in seconds only.
  const double sample_time_s = c.sample_time_s > 0 ? c.sample_time_s : p.sample_time_s;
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
  if (Status s = LoopsToProto(p, c, *loop, *interaction, *circle, sample_time_s, spectra,
                              &crossovers_hz, result);
      !s.ok()) {
    return s;
  }
  if (Status s = RgaToProto(request, p, crossovers_hz, result); !s.ok()) return s;
  if (Status s =
          LociToProto(request, *loop, criteria->circle_radius, sample_time_s, spectra, result);
      !s.ok()) {
    return s;
  }
  if (request.decoupling_frequency_hz() > 0) {
    if (Status s = DecouplingToProto(request.decoupling_frequency_hz(), p, result); !s.ok()) {
      return s;
    }
  }
  FillOutcome(request, result);
  return {};
}

}  // namespace servotune::analysis
