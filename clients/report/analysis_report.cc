// The analysis page (DESIGN.md §3.5): per loop the Bode and Nyquist plots of L_ll = (P C)_ll with
// the circle condition (M 7.14-7.15) and the Gershgorin bands (M 1.11), the RGA of P over
// frequency (M 1.9), the characteristic loci of L = P C (M Def. 1.7) and the interaction index
// (M 1.10). Loci and interaction index come from the result; the loops and the RGA over frequency
// need the request (plant and controller).
#include <cmath>

#include "builders.h"
#include "figures.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/mimo/rga.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

std::string LoopName(const v1::AnalysisResult& result, int l) {
  const std::string& name = result.loops(l).name();
  return name.empty() ? Format("loop %d", l + 1) : name;
}

Table LoopsTable(const v1::AnalysisResult& result) {
  Table t;
  t.title = Format(
      "Margins of L_ll with the other loops open; circle condition centre -%s, "
      "radius %s (M 7.14-7.15)",
      Num(result.circle_sigma()).c_str(), Num(result.circle_radius()).c_str());
  t.header = {"loop",
              "gain margin [dB]",
              "at [Hz]",
              "phase margin [deg]",
              "crossover [Hz]",
              "modulus margin",
              "peak |S| [dB]",
              "circle distance",
              "max interaction index",
              "Gershgorin clearance"};
  for (int l = 0; l < result.loops_size(); ++l) {
    const v1::LoopAnalysis& a = result.loops(l);
    t.rows.push_back(
        {LoopName(result, l), Num(a.margins().gain_margin_db(), "%.3g"),
         Num(a.margins().phase_crossover_hz()), Num(a.margins().phase_margin_deg(), "%.3g"),
         Num(a.margins().gain_crossover_hz()), Num(a.margins().modulus_margin(), "%.3g"),
         Num(a.margins().peak_sensitivity_db(), "%.3g"), Num(a.circle_distance(), "%.3g"),
         Num(a.max_interaction_index(), "%.3g"), Num(a.gershgorin_clearance(), "%.3g")});
  }
  const v1::CharacteristicLoci& loci = result.loci();
  t.note = Format(
      "Characteristic loci: min |1 + lambda_i| = %s at %s Hz (circle radius %s: %s); "
      "%d encirclements of -1; generalized Nyquist: %s.",
      Num(loci.min_distance_to_minus_one()).c_str(), Num(loci.min_distance_hz()).c_str(),
      Num(loci.circle_radius()).c_str(), loci.outside_circle() ? "outside" : "INSIDE",
      loci.encirclements(), result.nyquist_stable() ? "stable" : "NOT stable");
  return t;
}

Table RgaTable(const v1::AnalysisResult& result) {
  Table t;
  t.title = "RGA Lambda = P .* (P^-1)^T at chosen frequencies (M 1.9)";
  t.header = {"f [Hz]", "RGA number sum|Lambda - I|", "diagonal |Lambda_ii|"};
  for (const v1::RgaAtFrequency& r : result.rga()) {
    std::string diagonal;
    const int n = static_cast<int>(r.rga().rows());
    for (int i = 0; i < n && i * n + i < r.rga().re_size(); ++i) {
      if (i) diagonal += ", ";
      diagonal += Num(std::hypot(r.rga().re(i * n + i), r.rga().im(i * n + i)), "%.3g");
    }
    t.rows.push_back({Num(r.frequency_hz()), Num(r.rga_number(), "%.3g"), diagonal});
  }
  return t;
}

}  // namespace

Status BuildAnalysisPage(const v1::AnalysisResult& result, const v1::AnalysisRequest* request,
                         Page* page) {
  page->title = Format("Loop analysis: %d loops", result.loops_size());
  page->sections.push_back(Section{"Margins", "", {LoopsTable(result), RgaTable(result)}, {}});

  std::optional<frf::Frf> plant, loop;
  if (request != nullptr) {
    StatusOr<frf::Frf> p = frf::FromProto(request->plant());
    if (!p.ok()) return p.status().WithFieldPrefix("--request.plant");
    StatusOr<frf::Frf> c = frf::FromProto(request->controller());
    if (!c.ok()) return c.status().WithFieldPrefix("--request.controller");
    StatusOr<frf::Frf> l = mimo::LoopGain(*p, *c);
    if (!l.ok()) return l.status().WithFieldPrefix("--request");
    if (result.freq_hz_size() > 0 && result.freq_hz_size() != p->points()) {
      return InvalidArgument("--request.plant.freq_hz",
                             Format("has %d points; the result has %d (is it this result's "
                                    "request?)",
                                    p->points(), result.freq_hz_size()));
    }
    plant = std::move(*p);
    loop = std::move(*l);
  }
  const int K = loop ? loop->points() : result.freq_hz_size();
  const Eigen::ArrayXd grid =
      loop ? loop->freq_hz : Eigen::Map<const Eigen::ArrayXd>(result.freq_hz().data(), K);

  Section loops_section{"Loops", "", {}, {}};
  for (int l = 0; l < result.loops_size(); ++l) {
    const v1::LoopAnalysis& a = result.loops(l);
    const std::string name = LoopName(result, l);
    Figure bode = BodeFigure("bode-" + std::to_string(l + 1), "Bode of L_ll, " + name);
    Figure nyquist =
        NyquistFigure("nyquist-" + std::to_string(l + 1),
                      "Nyquist of L_ll, " + name +
                          ", with the circle (M 7.14) and the Gershgorin bands (M 1.11)");
    if (loop && l < loop->outputs) {
      const Eigen::ArrayXcd lll = loop->entry(l, l);
      AddBode(&bode, "L_" + name, grid, lll);
      const double fc = a.margins().gain_crossover_hz();
      if (fc > 0) bode.lines.push_back({true, fc, "crossover", "#888", 0});
      nyquist.series.push_back(NyquistCurve("L_" + name, grid, lll, "#1f77b4"));
      if (result.circle_radius() > 0) {
        nyquist.series.push_back(Circle("circle (M 7.14)", {-result.circle_sigma(), 0.0},
                                        result.circle_radius(), "#d62728"));
      }
      if (a.gershgorin_radius_size() == lll.size() && fc > 0) {
        std::vector<bool> band(lll.size());
        for (Eigen::Index k = 0; k < lll.size(); ++k)
          band[k] = grid[k] >= fc / 2 && grid[k] < 2 * fc;
        const Eigen::ArrayXd radius =
            Eigen::Map<const Eigen::ArrayXd>(a.gershgorin_radius().data(), lll.size());
        nyquist.series.push_back(
            Bands("Gershgorin bands, f_c/2 <= f < 2 f_c", lll, radius, band, 60, "#9ecae1"));
      }
    } else {
      bode.missing = NeedsRequest("the plant and controller FRFs");
      nyquist.missing = bode.missing;
    }
    loops_section.figures.push_back(std::move(bode));
    loops_section.figures.push_back(std::move(nyquist));
  }
  page->sections.push_back(std::move(loops_section));

  Section mimo_section{"Interaction", "", {}, {}};
  Figure rga = SpectrumFigure("rga", "RGA |Lambda_ij(jw)| of the plant over frequency (M 1.9)",
                              "|Lambda_ij| [-]");
  if (plant && plant->outputs == plant->inputs) {
    StatusOr<frf::Frf> lambda = mimo::RelativeGainArray(*plant);
    if (!lambda.ok()) return lambda.status().WithFieldPrefix("--request.plant");
    for (int o = 0; o < lambda->outputs; ++o) {
      for (int i = 0; i < lambda->inputs; ++i) {
        rga.series.push_back(Line(Format("Lambda_%d%d", o + 1, i + 1), Values(grid),
                                  Values(lambda->entry(o, i).abs()), "",
                                  o == i ? "solid" : "dash"));
      }
    }
  } else {
    rga.missing = plant ? "the plant is not square" : NeedsRequest("the plant FRF");
  }
  mimo_section.figures.push_back(std::move(rga));

  Figure loci_fig = NyquistFigure("loci", "Characteristic loci of L = P C (M Def. 1.7)");
  const v1::CharacteristicLoci& loci = result.loci();
  const int n = static_cast<int>(loci.count());
  if (n > 0 && result.freq_hz_size() == K && loci.re_size() == K * n && loci.im_size() == K * n) {
    const Eigen::ArrayXd f = Eigen::Map<const Eigen::ArrayXd>(result.freq_hz().data(), K);
    for (int i = 0; i < n; ++i) {
      Eigen::ArrayXcd lambda(K);
      for (int k = 0; k < K; ++k) lambda[k] = {loci.re(k * n + i), loci.im(k * n + i)};
      loci_fig.series.push_back(NyquistCurve(Format("locus %d", i + 1), f, lambda, ""));
    }
  } else if (loop) {
    StatusOr<mimo::CharacteristicLoci> tracked = mimo::TrackCharacteristicLoci(*loop);
    if (!tracked.ok()) return tracked.status();
    for (Eigen::Index i = 0; i < tracked->eigenvalues.cols(); ++i) {
      loci_fig.series.push_back(NyquistCurve(Format("locus %d", static_cast<int>(i + 1)),
                                             tracked->freq_hz, tracked->eigenvalues.col(i), ""));
    }
    loci_fig.notes.push_back("The result omits the spectra: loci computed from the request.");
  } else {
    loci_fig.missing =
        "the result omits the spectra (omit_spectra) and there is no request to "
        "compute them from (--request)";
  }
  if (loci.circle_radius() > 0 && loci_fig.missing.empty()) {
    loci_fig.series.push_back(Circle(Format("|1 + lambda| = %.3g", loci.circle_radius()),
                                     {-1.0, 0.0}, loci.circle_radius(), "#d62728"));
  }
  mimo_section.figures.push_back(std::move(loci_fig));

  Figure interaction = SpectrumFigure("interaction",
                                      "Interaction index: the Perron root of "
                                      "|P_lm / P_mm| over frequency (M 1.10)",
                                      "interaction index [-]");
  if (result.interaction_index_size() == K && K > 0) {
    interaction.series.push_back(
        Line("interaction index", Values(grid),
             {result.interaction_index().begin(), result.interaction_index().end()}));
  } else {
    interaction.missing = "the result omits the spectra (omit_spectra)";
  }
  mimo_section.figures.push_back(std::move(interaction));
  page->sections.push_back(std::move(mimo_section));
  return Status::Ok();
}

}  // namespace servotune::report
