// The resonant-filter design (resonant_filter.h): the request read (request.h), the filter
// frequencies picked, the design problem (6.14) solved by the CCP engine (resonant_design.h), and
// the result assembled (result.h).
#include "resonant_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "request.h"
#include "resonant_design.h"
#include "result.h"
#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/lti/filters.h"

namespace servotune::resonant_filter {
namespace {

using Eigen::ArrayXd;
using Eigen::ArrayXXcd;
using Eigen::ArrayXXd;
using Eigen::Index;
using Eigen::VectorXd;

// The true violation (relative to |1 + L|) an accepted iterate may have: the interior-point
// solutions meet their constraints to about this.
constexpr double kFeasibilityTolerance = 1e-8;

GivenLoops EvaluateGiven(const LoopData& data, const Settings& settings) {
  GivenLoops given;
  given.w = 1.0 + data.gp + data.gv;
  given.error = data.d.abs() / given.w.abs();               // |S d| (6.11)
  given.stroke = (data.gp * data.d).abs() / given.w.abs();  // (6.12)
  given.stroke_limit = given.stroke.maxCoeff();             // (6.13)
  given.error_scale = given.error.maxCoeff();
  given.modulus_bound.resize(data.cases());
  for (int c = 0; c < data.cases(); ++c) {
    given.modulus_bound[c] = std::min(settings.margin, given.w.col(c).abs().minCoeff());
  }
  return given;
}

// The filter frequencies when none are given: the largest peaks of the worst case's |S d|.
Status PickFrequencies(const LoopData& data, const GivenLoops& given, Settings* settings) {
  if (!settings->frequencies_hz.empty()) return Status::Ok();
  const ArrayXd worst = given.error.rowwise().maxCoeff();
  // Only frequencies below Nyquist can hold a filter.
  const double nyquist = 0.5 / settings->sample_time_s;
  const Index usable = (data.freq_hz < nyquist * (1 - 1e-12)).count();
  settings->frequencies_hz = LargestPeaksHz(data.freq_hz.head(usable), worst.head(usable),
                                            settings->n_filters, settings->min_spacing_hz);
  settings->identified = true;
  if (settings->frequencies_hz.empty()) {
    return InvalidArgument("frequencies_hz", "empty, and |S d| has no peak to put a filter at");
  }
  return Status::Ok();
}

StatusOr<ccp::Options> CcpOptions(const Settings& settings, const ResonantDesign& design) {
  ccp::Options options;
  options.max_iterations = settings.max_iterations;
  options.relative_tolerance = settings.tolerance;
  options.feasibility_tolerance = kFeasibilityTolerance;
  options.initial_trust_radius = settings.trust_region;
  options.max_trust_radius = std::max(1e3, settings.trust_region);
  options.min_trust_radius = std::min(1e-9, settings.trust_region);
  // |delta rho_1| <= r and |delta rho_2| / (2 zeta_r) <= r: both weights move the term's response
  // at w_i (rho_1 - j rho_2 / (2 zeta_r)) by at most r. gamma is free.
  options.trust_region_scale = VectorXd::Ones(design.num_variables());
  for (int j = 1; j < design.num_rho(); j += 2) options.trust_region_scale[j] = 2 * settings.zeta_r;
  options.trust_region_scale[design.gamma_index()] = std::numeric_limits<double>::infinity();
  options.use_screening = !settings.full_grid;
  options.screening.initial_stride = std::max(50, design.grid_size() / 1000);
  options.screening.max_points_per_round = 400;
  // The seeds (SeedPoints) cover the neighbourhoods that matter; grid neighbours of violated
  // points only made the working sets larger (measured: 30 % more points, no fewer rounds).
  options.screening.neighbours = 0;
  options.screening.violation_tolerance = 1e-9;
  options.solver.backend = settings.backend;
  // 1e-8: at the default 1e-9 the native method ran into its iteration limit on the late
  // subproblems (three failed solves and trust-region cuts before the last steps), at no gain in
  // the design; an accepted step is checked against (6.14) itself anyway.
  options.solver.feasibility_tolerance = 1e-8;
  options.solver.gap_tolerance = 1e-8;
  if (std::string error; !options.IsValid(&error)) {
    return Status(StatusCode::kInternal, "ccp options: " + error);
  }
  return options;
}

}  // namespace

std::vector<double> LargestPeaksHz(const ArrayXd& freq_hz, const ArrayXd& magnitude, int count,
                                   double min_spacing_hz) {
  std::vector<Index> maxima;
  for (Index k = 1; k + 1 < freq_hz.size(); ++k) {
    if (magnitude[k] > magnitude[k - 1] && magnitude[k] >= magnitude[k + 1]) maxima.push_back(k);
  }
  std::stable_sort(maxima.begin(), maxima.end(),
                   [&](Index a, Index b) { return magnitude[a] > magnitude[b]; });
  std::vector<double> picked;
  for (Index k : maxima) {
    if (static_cast<int>(picked.size()) >= count) break;
    const bool apart = std::all_of(picked.begin(), picked.end(), [&](double f) {
      return std::abs(freq_hz[k] - f) >= min_spacing_hz;
    });
    if (apart) picked.push_back(freq_hz[k]);
  }
  return picked;
}

Status Design(const v1::ResonantFilterRequest& request, v1::ResonantFilterResult* result,
              const plugin::Context& context) {
  const Clock::time_point start = Clock::now();
  LoopData data;
  Settings settings;
  if (Status s = ReadRequest(request, &data, &settings); !s.ok()) return s;
  const GivenLoops given = EvaluateGiven(data, settings);
  if (Status s = PickFrequencies(data, given, &settings); !s.ok()) return s;
  lti::ResonantFilter shape;
  for (double f : settings.frequencies_hz) shape.terms.push_back({f, settings.zeta_r, 0.0, 0.0});
  StatusOr<std::vector<lti::ResonantFilter::Basis>> bases =
      shape.Bases(data.freq_hz, settings.sample_time_s);
  if (!bases.ok()) return bases.status().WithFieldPrefix("frequencies_hz");

  ResonantDesign design(data, settings, *bases, given.stroke_limit, given.modulus_bound,
                        given.error_scale, context);
  StatusOr<ccp::Options> options = CcpOptions(settings, design);
  if (!options.ok()) return options.status();
  VectorXd x = VectorXd::Zero(design.num_variables());
  x[design.gamma_index()] = -design.Objective(x);  // = 1 by the scaling
  ccp::Summary summary;
  ccp::Solve(*options, design, &x, &summary);
  if (context.cancelled()) return plugin::Context::Cancelled();
  return AssembleResult(request, data, settings, given, shape, design, x, summary, start, result);
}

}  // namespace servotune::resonant_filter
