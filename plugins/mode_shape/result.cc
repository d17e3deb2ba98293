// The mode_shape result (result.h).
#include "result.h"

#include <string>

#include "servotune/sdk/decibel.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/lti/filter_proto.h"
#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/solver_summary_proto.h"

namespace servotune::mode_shape {
namespace {

constexpr double kPi = EIGEN_PI;

Status NotchToProto(double frequency_hz, double zeta_num, double zeta_den,
                    const Eigen::ArrayXd& freq_hz, double sample_time_s,
                    v1::ModeShapeNotch* proto) {
  proto->set_frequency_hz(frequency_hz);
  proto->set_zeta_num(zeta_num);
  proto->set_zeta_den(zeta_den);
  proto->set_depth_db(-Db(zeta_num / zeta_den));
  StatusOr<v1::Filter> filter = lti::ToFilterProto(
      lti::NotchFilter::AtFrequency(frequency_hz, zeta_num, zeta_den), freq_hz, sample_time_s);
  if (!filter.ok()) return filter.status();
  *proto->mutable_filter() = std::move(*filter);
  return Status::Ok();
}

void ModeToProto(const DesignInput& in, const ModeWork& work, v1::ModeShapeMode* mode) {
  const ModeShapeEstimate& estimate = work.estimate;
  for (int k : work.lines.index) mode->add_line_frequencies_hz(in.freq_hz()(k));
  mode->set_frequency_hz(work.lines.peak_hz);
  mode->set_target_frequency_hz(work.target_hz);
  for (double t : estimate.angles_rad) mode->add_angles_deg(t * 180.0 / kPi);
  for (double e : estimate.shape) mode->add_mode_shape(e);
  mode->set_cost(estimate.cost);
  mode->set_cost_axis_aligned(estimate.cost_axis_aligned);
  mode->set_best_axis(static_cast<uint32_t>(estimate.best_axis));
  const Eigen::MatrixXd t = Transformation(estimate.shape);
  WriteRealMatrix(in.side == Side::kInput ? t : Eigen::MatrixXd(t.transpose()),
                  mode->mutable_transformation());
  mode->set_other_columns_db(work.other_columns_db);
  mode->set_removed_from_other_columns_db(work.removed_from_other_columns_db);
  ga::ToProto(estimate.search, mode->mutable_search());
  if (estimate.refined) {
    ga::ToProto(estimate.refinement, mode->mutable_refinement());
  } else {
    SkippedToProto("nelder_mead", mode->mutable_refinement());
  }
}

// Every directional notch into its mode, and the conventional ones per loop and mode.
Status NotchesToProto(const DesignInput& in, const ModeShapeDesign& design,
                      v1::ModeShapeResult* result) {
  const int modes = static_cast<int>(design.sites.size());
  for (int i = 0; i < modes; ++i) {
    Status s = NotchToProto(design.sites[i].frequency_hz, design.directional.zeta_num[i],
                            design.directional.zeta_den[i], in.freq_hz(), in.sample_time_s,
                            result->mutable_modes(i)->mutable_notch());
    if (!s.ok()) return s.WithFieldPrefix(Format("modes[%d].notch", i));
  }
  for (int j = 0; j < in.r; ++j) {
    for (int i = 0; i < modes; ++i) {
      v1::ConventionalNotch* notch = result->add_conventional_notches();
      notch->set_loop(static_cast<uint32_t>(j));
      notch->set_mode(static_cast<uint32_t>(i));
      const TunedNotches& own = design.conventional[j];
      Status s = NotchToProto(design.sites[i].frequency_hz, own.zeta_num[i], own.zeta_den[i],
                              in.freq_hz(), in.sample_time_s, notch->mutable_notch());
      if (!s.ok()) return s;
    }
  }
  return Status::Ok();
}

// The report a person reads.
std::string Report(const DesignInput& in, const ModeShapeDesign& design,
                   const v1::ModeShapeResult& result) {
  const int modes = result.modes_size();
  const ModeShapeOptions& options = in.options;
  std::string text = Format("Directional notch filters (Hoogendijk et al. 2014), %s side\n",
                            result.side().c_str());
  text += Format(
      "  GA population %d x %d generations, seed %llu, refinement %s, %d line(s) per mode\n",
      options.ga.population, options.ga.generations,
      static_cast<unsigned long long>(options.ga.seed), result.refinement().c_str(), in.lines);
  text +=
      "  mode  f [Hz]     J          J axis     other cols [dB]  notch zeta_num  zeta_den  depth "
      "[dB]  angles [deg]\n";
  for (int i = 0; i < modes; ++i) {
    const auto& m = result.modes(i);
    std::string angles;
    for (double a : m.angles_deg()) angles += Format(" %.3f", a);
    text +=
        Format("  %4d  %-9.4g  %-9.3g  %-9.3g  %-15.1f  %-14.4g  %-8.4g  %-10.1f %s\n", i + 1,
               m.frequency_hz(), m.cost(), m.cost_axis_aligned(), m.other_columns_db(),
               m.notch().zeta_num(), m.notch().zeta_den(), m.notch().depth_db(), angles.c_str());
  }
  text += Format(
      "  loci min |1 + lambda|: before %.4g (%.4g Hz), directional %.4g (%.4g Hz), "
      "conventional %.4g (%.4g Hz); circle %.3g\n",
      design.loci_before.value, design.loci_before.freq_hz, design.loci_after.value,
      design.loci_after.freq_hz, design.loci_conventional.value, design.loci_conventional.freq_hz,
      in.radius);
  text += Format("  notch states: directional %d, one notch per loop per mode %d\n", 2 * modes,
                 2 * modes * in.r);
  text += "  tuning: " + design.directional.summary.BriefReport() + "\n";
  text += Format("  %s%s\n",
                 design.feasible ? "feasible" : "NOT feasible: ", design.explanation.c_str());
  return text;
}

}  // namespace

Status AssembleResult(const DesignInput& in, const ModeShapeDesign& design, Clock::time_point start,
                      v1::ModeShapeResult* result) {
  const ModeShapeOptions& options = in.options;
  const int modes = static_cast<int>(design.modes.size());
  for (const ModeWork& work : design.modes) ModeToProto(in, work, result->add_modes());
  result->set_side(in.side == Side::kInput ? "input" : "output");
  result->set_seed(options.ga.seed);
  result->set_population(static_cast<uint32_t>(options.ga.population));
  result->set_generations(static_cast<uint32_t>(options.ga.generations));
  result->set_refinement(options.refine ? "nelder_mead" : "none");
  result->set_lines_per_mode(static_cast<uint32_t>(in.lines));
  result->set_circle_radius(in.radius);
  result->set_sample_time_s(in.sample_time_s);
  result->set_loci_distance_before(design.loci_before.value);
  result->set_loci_distance_before_hz(design.loci_before.freq_hz);
  result->set_loci_distance_after(design.loci_after.value);
  result->set_loci_distance_after_hz(design.loci_after.freq_hz);
  result->set_loci_distance_conventional(design.loci_conventional.value);
  result->set_loci_distance_conventional_hz(design.loci_conventional.freq_hz);
  result->set_notch_order_directional(static_cast<uint32_t>(2 * modes));
  result->set_notch_order_conventional(static_cast<uint32_t>(2 * modes * in.r));
  if (Status s = NotchesToProto(in, design, result); !s.ok()) return s;
  result->set_solve_time_s(Seconds(start));

  v1::DesignOutcome* outcome = result->mutable_outcome();
  outcome->set_feasible(design.feasible);
  outcome->set_explanation(design.explanation);
  const TunedNotches& tuned = design.directional;
  ga::ToProto(tuned.summary, outcome->mutable_solver());
  outcome->mutable_solver()->set_message(
      tuned.summary.message + Format(" (%d screening round(s), %d of %d grid points active)",
                                     tuned.rounds, tuned.active_points, in.grid()));
  outcome->set_report(Report(in, design, *result));
  AddMetric(outcome, "loci_distance", "", design.loci_before.value, design.loci_after.value,
            v1::Metric::HIGHER);
  AddMetric(outcome, "loci_distance_conventional", "", design.loci_before.value,
            design.loci_conventional.value, v1::Metric::HIGHER);
  return Status::Ok();
}

}  // namespace servotune::mode_shape
