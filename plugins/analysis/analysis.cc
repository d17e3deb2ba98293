#include "analysis.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "report.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/decoupling.h"
#include "servotune/sdk/mimo/interaction.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/margins.h"
#include "servotune/sdk/mimo/rga.h"

namespace servotune::analysis {
namespace {

constexpr double kDefaultCircleRadius = 0.5;  // H §4
constexpr double kDefaultGainMarginDb = 4.0;  // M ch. 7
constexpr double kDefaultPhaseMarginDeg = 20.0;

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

void ToProto(const Eigen::MatrixXd& m, v1::RealMatrix* p) {
  p->set_rows(static_cast<uint32_t>(m.rows()));
  p->set_cols(static_cast<uint32_t>(m.cols()));
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) p->add_data(m(r, c));
}

void ToProto(const Eigen::MatrixXcd& m, v1::ComplexMatrix* p) {
  p->set_rows(static_cast<uint32_t>(m.rows()));
  p->set_cols(static_cast<uint32_t>(m.cols()));
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      p->add_re(m(r, c).real());
      p->add_im(m(r, c).imag());
    }
  }
}

// sum |offdiag| / sum |diag|: how far from diagonal a square matrix is.
double OffDiagonalRatio(const Eigen::MatrixXcd& m) {
  const double diag = m.diagonal().cwiseAbs().sum();
  const double all = m.cwiseAbs().sum();
  return diag > 0 ? (all - diag) / diag : std::numeric_limits<double>::infinity();
}

Status CheckParameter(double value, const char* field, bool allow_zero_default) {
  if (!std::isfinite(value) || value < 0 || (!allow_zero_default && value == 0)) {
    return InvalidArgument(field, std::to_string(value) + " must be finite and positive");
  }
  return {};
}

}  // namespace

Criteria CriteriaOf(const v1::AnalysisRequest& request) {
  Criteria c;
  c.circle_radius = request.circle_radius() > 0 ? request.circle_radius() : kDefaultCircleRadius;
  c.gain_margin_db = request.gain_margin_db() > 0 ? request.gain_margin_db() : kDefaultGainMarginDb;
  c.phase_margin_deg =
      request.phase_margin_deg() > 0 ? request.phase_margin_deg() : kDefaultPhaseMarginDeg;
  return c;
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

  const Criteria criteria = CriteriaOf(request);
  const double radius = criteria.circle_radius;
  if (Status s = CheckParameter(request.circle_radius(), "circle_radius", true); !s.ok()) return s;
  if (Status s = CheckParameter(request.gain_margin_db(), "gain_margin_db", true); !s.ok())
    return s;
  if (Status s = CheckParameter(request.phase_margin_deg(), "phase_margin_deg", true); !s.ok()) {
    return s;
  }
  if (Status s = CheckParameter(request.decoupling_frequency_hz(), "decoupling_frequency_hz", true);
      !s.ok()) {
    return s;
  }
  auto circle = mimo::MarginCircleFrom(criteria.gain_margin_db, criteria.phase_margin_deg);
  if (!circle.ok()) return circle.status();  // names gain_margin_db or phase_margin_deg itself

  const int n = p.outputs;
  const bool spectra = !request.omit_spectra();
  // Delay margins in samples of the controller's clock (the plant's when the controller FRF is
  // continuous); 0: continuous data, delays in seconds only.
  const double sample_time_s = c.sample_time_s > 0 ? c.sample_time_s : p.sample_time_s;
  auto loop = mimo::LoopGain(p, c);
  if (!loop.ok()) return loop.status();
  auto interaction = mimo::InteractionIndex(p);
  if (!interaction.ok()) return interaction.status().WithFieldPrefix("plant");
  auto radii = mimo::GeneralizedGershgorinRadius(p, c);
  if (!radii.ok()) return radii.status();
  auto diagonal = mimo::DiagonalLoopGain(p, c);
  if (!diagonal.ok()) return diagonal.status();

  result->Clear();
  for (int k = 0; k < p.points(); ++k) result->add_freq_hz(p.freq_hz(k));
  result->set_circle_sigma(circle->sigma);
  result->set_circle_radius(circle->radius);
  if (spectra) {
    for (int k = 0; k < p.points(); ++k) result->add_interaction_index((*interaction)(k));
  }

  std::vector<double> crossovers_hz;
  for (int l = 0; l < n; ++l) {
    auto margins = mimo::SisoMargins(*loop, l);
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
    const Eigen::ArrayXcd l_ll = loop->entry(l, l);
    auto distance = mimo::CircleDistance(p.freq_hz, l_ll, *circle);
    if (!distance.ok()) return distance.status();
    la->set_circle_distance(distance->value);
    la->set_circle_distance_hz(distance->freq_hz);
    la->mutable_margins()->set_circle_distance(distance->value);

    // Interaction around the crossover, where the thesis uses the Gershgorin bands (M 7.3).
    const double fc = margins->gain_crossings.empty() ? 0.0 : margins->gain_crossings[0].freq_hz;
    crossovers_hz.push_back(fc);
    double max_lambda = 0.0;
    for (int k = 0; k < p.points(); ++k) {
      if (fc > 0 && p.freq_hz(k) >= fc / 2 && p.freq_hz(k) < 2 * fc) {
        max_lambda = std::max(max_lambda, (*interaction)(k));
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

  // RGA at the requested frequencies, or at the first grid point and each loop's crossover.
  std::vector<double> rga_hz(request.rga_frequencies_hz().begin(),
                             request.rga_frequencies_hz().end());
  if (rga_hz.empty()) {
    rga_hz.push_back(p.freq_hz(0));
    for (double fc : crossovers_hz)
      if (fc > 0) rga_hz.push_back(fc);
  }
  for (size_t i = 0; i < rga_hz.size(); ++i) {
    const std::string field = "rga_frequencies_hz[" + std::to_string(i) + "]";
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
    ToProto(*rga, r->mutable_rga());
    r->set_rga_number(mimo::RgaNumber(*rga));
  }

  // Characteristic loci of L = P C and the generalized Nyquist test.
  auto loci = mimo::TrackCharacteristicLoci(*loop);
  if (!loci.ok()) return loci.status();
  mimo::GridMinimum closest = mimo::LociDistanceToPoint(*loci);
  v1::CharacteristicLoci* lp = result->mutable_loci();
  lp->set_count(static_cast<uint32_t>(n));
  if (spectra) {
    for (int k = 0; k < p.points(); ++k) {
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
  auto nyquist = mimo::NyquistStability(*loop, nyquist_options);
  if (!nyquist.ok()) return nyquist.status();
  lp->set_encirclements(nyquist->encirclements);
  auto locus_margins = mimo::LociMargins(*loci);
  if (!locus_margins.ok()) return locus_margins.status();
  for (const mimo::LoopMargins& m : *locus_margins)
    ToProto(m, sample_time_s, lp->add_locus_margins());
  result->set_nyquist_stable(nyquist->stable);
  result->set_poles_at_origin(nyquist->poles_at_origin);

  if (request.decoupling_frequency_hz() > 0) {
    auto dec = mimo::StaticRealDecoupling(p, request.decoupling_frequency_hz());
    if (!dec.ok()) return dec.status().WithFieldPrefix("decoupling_frequency_hz");
    v1::Decoupling* d = result->mutable_decoupling();
    d->set_frequency_hz(dec->freq_hz);
    ToProto(dec->t_u, d->mutable_t_u());
    ToProto(dec->t_y, d->mutable_t_y());
    d->set_offdiagonal_ratio_before(OffDiagonalRatio(p.at(dec->index)));
    d->set_offdiagonal_ratio_after(OffDiagonalRatio(dec->decoupled));
  }

  result->set_report(AnalysisReport(request, *result));
  return {};
}

}  // namespace servotune::analysis
