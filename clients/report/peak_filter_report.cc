// The peak_filter page (M ch. 7): per designed axis the Nyquist plane of L = P_ll C_l before and
// after the filter with the circle condition (7.14-7.15) and the generalized Gershgorin bands
// (7.16-7.17, where they are imposed), |S_ll| of the MIMO loop before and after every filter, and
// the error spectrum before and after (e_w = S_w S^-1 e, 7.29); the filters' Bode plots.
#include <cmath>

#include "builders.h"
#include "figures.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

const char* const kBefore = "#7f7f7f";
const char* const kAfter = "#1f77b4";

// The request's data on the result's grid.
struct Stage {
  frf::Frf plant, controller, error;  // P (n x n), diag C, e (n x 1)
};

StatusOr<Stage> ReadStage(const v1::PeakFilterRequest& request, const Eigen::ArrayXd& grid) {
  Stage stage;
  StatusOr<frf::Frf> p = frf::FromProto(request.plant());
  if (!p.ok()) return p.status().WithFieldPrefix("--request.plant");
  StatusOr<frf::Frf> c = frf::FromProto(request.controller());
  if (!c.ok()) return c.status().WithFieldPrefix("--request.controller");
  if (p->points() != grid.size() || !(p->freq_hz == grid).all()) {
    return InvalidArgument("--request.plant.freq_hz",
                           Format("has %d points; the result's grid has %d (is it the request "
                                  "of this result?)",
                                  p->points(), static_cast<int>(grid.size())));
  }
  if (Status s = frf::SameGrid(*p, *c, "plant", "controller"); !s.ok())
    return s.WithFieldPrefix("--request");
  stage.plant = std::move(*p);
  // The method uses the controller's diagonal only (7.3).
  std::vector<Eigen::ArrayXcd> diagonal;
  for (int l = 0; l < stage.plant.outputs; ++l) diagonal.push_back(c->entry(l, l));
  StatusOr<frf::Frf> cd = frf::Diagonal(grid, diagonal);
  if (!cd.ok()) return cd.status();
  stage.controller = std::move(*cd);
  const bool has_error = request.has_error_spectrum();
  StatusOr<frf::Frf> spectrum =
      frf::FromProto(has_error ? request.error_spectrum() : request.disturbance_spectrum());
  if (!spectrum.ok()) return spectrum.status().WithFieldPrefix("--request.error_spectrum");
  if (has_error) {
    stage.error = std::move(*spectrum);
  } else {
    // e = S d without the filters.
    StatusOr<frf::Frf> loop = mimo::LoopGain(stage.plant, stage.controller);
    if (!loop.ok()) return loop.status();
    StatusOr<frf::Frf> s = mimo::Sensitivity(*loop);
    if (!s.ok()) return s.status();
    StatusOr<frf::Frf> e = frf::Multiply(*s, *spectrum);
    if (!e.ok()) return e.status();
    stage.error = std::move(*e);
  }
  return stage;
}

Table AxesTable(const v1::PeakFilterResult& result) {
  Table t;
  t.title = "Filters per axis: F(s) = (s^2 + 2 rho w s + w^2) / (s^2 + 2 eta w s + w^2) (7.1)";
  t.header = {"axis",
              "feasible",
              "f [Hz]",
              "rho",
              "eta",
              "peak [dB]",
              "alpha",
              "RMS e before",
              "RMS e after",
              "change",
              "|S| at f before [dB]",
              "after [dB]"};
  for (const v1::PeakFilterAxis& a : result.axes()) {
    t.rows.push_back({a.name(), a.feasible() ? "yes" : "NO", Num(a.frequency_hz()), Num(a.rho()),
                      Num(a.eta()), Num(a.peak_gain_db(), "%.3g"), Num(a.alpha()),
                      Num(a.rms_error_before()), Num(a.rms_error_after()),
                      Percent(a.rms_error_after(), a.rms_error_before()),
                      Num(a.sensitivity_at_peak_db_before(), "%.3g"),
                      Num(a.sensitivity_at_peak_db_after(), "%.3g")});
  }
  t.note = Format(
      "Characteristic loci of the MIMO loop, min |1 + lambda_i(P C F)|: %s without, "
      "%s with the filters. RMS over the grid of the one-sided amplitude spectral "
      "density.",
      Num(result.loci_distance_before()).c_str(), Num(result.loci_distance_after()).c_str());
  return t;
}

Table MarginsTable(const v1::PeakFilterResult& result) {
  Table t;
  t.title = Format(
      "Margins of L = P_ll C_l (F_l); circle condition centre -%s, radius %s "
      "(7.14-7.15); Gershgorin clearance min |1 + L| - lambda |L| over the band",
      Num(result.circle_sigma()).c_str(), Num(result.circle_radius()).c_str());
  t.header = {"axis",
              "",
              "gain margin [dB]",
              "phase margin [deg]",
              "crossover [Hz]",
              "modulus margin",
              "circle distance",
              "Gershgorin clearance",
              "band [Hz]"};
  for (const v1::PeakFilterAxis& a : result.axes()) {
    for (const auto& [label, m] :
         {std::pair<const char*, const v1::PeakFilterMargins*>{"before", &a.before()},
          {"after", &a.after()}}) {
      t.rows.push_back({a.name(), label, Num(m->siso().gain_margin_db(), "%.3g"),
                        Num(m->siso().phase_margin_deg(), "%.3g"),
                        Num(m->siso().gain_crossover_hz()), Num(m->siso().modulus_margin(), "%.3g"),
                        Num(m->siso().circle_distance(), "%.3g"),
                        Num(m->gershgorin_clearance(), "%.3g"),
                        Num(a.gershgorin_band_lower_hz(), "%.3g") + " - " +
                            Num(a.gershgorin_band_upper_hz(), "%.3g")});
    }
  }
  return t;
}

}  // namespace

Status BuildPeakFilterPage(const v1::PeakFilterResult& result, const v1::PeakFilterRequest* request,
                           Page* page) {
  page->title = Format("Peak filters: %d axis design%s", result.axes_size(),
                       result.axes_size() == 1 ? "" : "s");
  StatusOr<frf::Frf> predicted = frf::FromProto(result.predicted_error_spectrum());
  if (!predicted.ok()) return predicted.status().WithFieldPrefix("result.predicted_error_spectrum");
  const Eigen::ArrayXd& grid = predicted->freq_hz;
  const int n = predicted->outputs;
  std::optional<Stage> stage;
  if (request != nullptr) {
    StatusOr<Stage> s = ReadStage(*request, grid);
    if (!s.ok()) return s.status();
    stage = std::move(*s);
  }
  Section summary{"Design", "", {AxesTable(result), MarginsTable(result)}, {}};
  page->sections.push_back(std::move(summary));

  // Every feasible filter, for the MIMO loop with filters (as the plugin forms it).
  std::vector<Eigen::ArrayXcd> filters(n, Eigen::ArrayXcd::Ones(grid.size()));
  std::vector<frf::Frf> filter_frfs;
  Figure bode = BodeFigure("filters-bode", "The filters F_l (as implemented)");
  for (const v1::PeakFilterAxis& a : result.axes()) {
    StatusOr<frf::Frf> f = frf::FromProto(a.filter().frf());
    if (!f.ok()) return f.status().WithFieldPrefix("result.axes.filter.frf");
    if (f->points() != grid.size()) {
      return InvalidArgument("result.axes.filter.frf", "is not on the result's grid");
    }
    if (a.feasible() && static_cast<int>(a.axis()) < n) filters[a.axis()] = f->entry(0, 0);
    AddBode(&bode, "F " + a.name(), f->freq_hz, f->entry(0, 0));
    filter_frfs.push_back(std::move(*f));
  }
  std::optional<frf::Frf> s_before, s_after;
  if (stage) {
    StatusOr<frf::Frf> loop = mimo::LoopGain(stage->plant, stage->controller);
    if (!loop.ok()) return loop.status();
    StatusOr<frf::Frf> sb = mimo::Sensitivity(*loop);
    if (!sb.ok()) return sb.status();
    StatusOr<frf::Frf> cf = frf::Diagonal(grid, filters);
    if (!cf.ok()) return cf.status();
    StatusOr<frf::Frf> ccf = frf::Multiply(stage->controller, *cf);
    if (!ccf.ok()) return ccf.status();
    StatusOr<frf::Frf> loop_after = mimo::LoopGain(stage->plant, *ccf);
    if (!loop_after.ok()) return loop_after.status();
    StatusOr<frf::Frf> sa = mimo::Sensitivity(*loop_after);
    if (!sa.ok()) return sa.status();
    s_before = std::move(*sb);
    s_after = std::move(*sa);
  }

  for (int i = 0; i < result.axes_size(); ++i) {
    const v1::PeakFilterAxis& a = result.axes(i);
    const int l = static_cast<int>(a.axis());
    Section section;
    section.title = Format("Axis %s: filter at %.4g Hz", a.name().c_str(), a.frequency_hz());

    Figure nyquist = NyquistFigure("nyquist-" + a.name(),
                                   "Nyquist of L = P_ll C_l, before and after the filter, with "
                                   "the circle (7.14) and the Gershgorin bands (7.17)");
    Figure sensitivity = SpectrumFigure("sensitivity-" + a.name(),
                                        "|S_ll| of the MIMO loop (I + P C F)^-1, before and "
                                        "after every filter",
                                        "|S| [dB]");
    sensitivity.y[0].log = false;
    // One-sided amplitude spectral density of the axis' error [axis unit / sqrt(Hz)].
    const std::string unit = stage && l < static_cast<int>(stage->plant.output_units.size()) &&
                                     !stage->plant.output_units[l].empty()
                                 ? stage->plant.output_units[l]
                                 : "axis unit";
    Figure error = SpectrumFigure("error-" + a.name(),
                                  "Error spectrum e_l before and after (e_w = S_w S^-1 e, 7.29)",
                                  "|e| [" + unit + "/sqrt(Hz)]");
    if (stage) {
      const Eigen::ArrayXcd l0 = stage->plant.entry(l, l) * stage->controller.entry(l, l);
      const Eigen::ArrayXcd l1 = l0 * filter_frfs[i].entry(0, 0);
      nyquist.series.push_back(NyquistCurve("L before", grid, l0, kBefore, "dash"));
      nyquist.series.push_back(NyquistCurve("L after", grid, l1, kAfter));
      nyquist.series.push_back(Circle(Format("circle: centre -%.3g, radius %.3g (7.14)",
                                             result.circle_sigma(), result.circle_radius()),
                                      {-result.circle_sigma(), 0.0}, result.circle_radius(),
                                      "#d62728"));
      std::vector<bool> band(grid.size());
      Eigen::ArrayXd lambda = Eigen::ArrayXd::Zero(grid.size());
      for (Eigen::Index k = 0; k < grid.size(); ++k) {
        band[k] = grid[k] >= a.gershgorin_band_lower_hz() && grid[k] < a.gershgorin_band_upper_hz();
        if (k < result.interaction_index_size()) lambda[k] = result.interaction_index(k);
      }
      nyquist.series.push_back(Bands("Gershgorin bands before (lambda |L|)", l0, lambda * l0.abs(),
                                     band, 60, "#bbbbbb"));
      nyquist.series.push_back(
          Bands("Gershgorin bands after", l1, lambda * l1.abs(), band, 60, "#9ecae1"));
      nyquist.notes.push_back(
          Format("Bands: circles of radius lambda(w) |L(jw)| around L(jw) for %.3g <= f < %.3g Hz, "
                 "where (7.21) is imposed (at most 60 drawn, evenly over the band's grid points); "
                 "-1 must stay outside every one and outside the red circle.",
                 a.gershgorin_band_lower_hz(), a.gershgorin_band_upper_hz()));
      sensitivity.series.push_back(
          Line("|S_ll| before", Values(grid), MagnitudeDb(s_before->entry(l, l)), kBefore, "dash"));
      sensitivity.series.push_back(
          Line("|S_ll| after", Values(grid), MagnitudeDb(s_after->entry(l, l)), kAfter));
      Eigen::ArrayXd abs_e = stage->error.entry(l, 0).abs();
      error.series.push_back(Line("e before", Values(grid), Values(abs_e), kBefore, "dash"));
    } else {
      nyquist.missing = NeedsRequest("the plant and controller FRFs");
      sensitivity.missing = NeedsRequest("the plant and controller FRFs");
      error.notes.push_back(
          "The error before the filter needs the request's spectrum "
          "(--request); shown: after only.");
    }
    sensitivity.lines.push_back({true, a.frequency_hz(), "filter", "#888", 0});
    error.lines.push_back({true, a.frequency_hz(), "filter", "#888", 0});
    error.series.push_back(
        Line("e after", Values(grid), Values(predicted->entry(l, 0).abs()), kAfter));
    section.figures = {std::move(nyquist), std::move(sensitivity), std::move(error)};
    page->sections.push_back(std::move(section));
  }
  page->sections.push_back(Section{"Filters", "", {}, {std::move(bode)}});
  return Status::Ok();
}

}  // namespace servotune::report
