// clients/report: the numbers the figures draw, checked against the plugins' own figures for the
// same design (computed by the plugins along their own code paths): |S_ll| at the filter
// frequency, the RMS of the predicted error, the circle distance of L after the filter, the
// Gershgorin bands keeping -1 out, min |1 + L| per case and the worst error and stroke of the
// resonant filters, the loci distances of the directional notches, the analysis' circle distance
// and RGA, the ILC traces' RMS; figures that need the request say so without it; the result kind
// is told from the fields; the page holds the data exactly (base64 float64) and no link outside.
#include "servotune/report/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "builders.h"
#include "outcome.h"
#include "page_html.h"
#include "result_file.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/plugin_loader.h"
#include "servotune/v1/fleet_index.pb.h"
#include "servotune/v1/peak_filter.pb.h"

namespace servotune::report {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/";

// Runs a bundled example's request through the plugin, in this process.
template <typename Request, typename Result>
void Design(const std::string& plugin, const std::string& request_file, Request* request,
            Result* result, void (*edit)(Request*) = nullptr) {
  ASSERT_TRUE(ReadJsonFile(kExamples + request_file, request).ok());
  if (edit) edit(request);
  static plugin::PluginSet plugins = plugin::LoadPluginDirectory(SERVOTUNE_PLUGIN_DIR);
  const plugin::LoadedPlugin* p = plugins.Find(plugin);
  ASSERT_NE(p, nullptr) << plugin;
  plugin::RunOutcome outcome = p->Run(request->SerializeAsString());
  ASSERT_TRUE(outcome.status.ok()) << outcome.status.ToString();
  ASSERT_TRUE(result->ParseFromString(outcome.result));
}

const Figure& FindFigure(const Page& page, const std::string& id) {
  for (const Section& s : page.sections)
    for (const Figure& f : s.figures)
      if (f.id == id) return f;
  ADD_FAILURE() << "no figure " << id;
  static Figure none;
  return none;
}

const Series& FindSeries(const Figure& f, const std::string& name) {
  for (const Series& s : f.series)
    if (s.name == name) return s;
  ADD_FAILURE() << "figure " << f.id << " has no series " << name;
  static Series none;
  return none;
}

double Min(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double Max(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// ---- peak_filter ----------------------------------------------------------------------------

class PeakFilterPage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Design("peak_filter", "peak_filter_request.json", &request_, &result_);
  }
  static v1::PeakFilterRequest request_;
  static v1::PeakFilterResult result_;
};
v1::PeakFilterRequest PeakFilterPage::request_;
v1::PeakFilterResult PeakFilterPage::result_;

TEST_F(PeakFilterPage, SensitivityAndErrorAgreeWithThePlugin) {
  Page page;
  ASSERT_TRUE(BuildPeakFilterPage(result_, &request_, &page).ok());
  ASSERT_GT(result_.axes_size(), 0);
  for (const v1::PeakFilterAxis& a : result_.axes()) {
    SCOPED_TRACE(a.name());
    const Figure& s = FindFigure(page, "sensitivity-" + a.name());
    const Series& after = FindSeries(s, "|S_ll| after");
    const Series& before = FindSeries(s, "|S_ll| before");
    // The filter sits on a grid line (the peak of |e|): |S| there, as the plugin reports it.
    const auto k = std::find(after.x.begin(), after.x.end(), a.frequency_hz()) - after.x.begin();
    ASSERT_LT(k, static_cast<long>(after.x.size()));
    EXPECT_NEAR(after.y[k], a.sensitivity_at_peak_db_after(), 1e-6);
    EXPECT_NEAR(before.y[k], a.sensitivity_at_peak_db_before(), 1e-6);
    // RMS of the drawn predicted error spectrum: sqrt(int |e|^2 df), trapezoidal in linear f.
    const Series& e = FindSeries(FindFigure(page, "error-" + a.name()), "e after");
    double integral = 0;
    for (std::size_t j = 1; j < e.x.size(); ++j)
      integral += 0.5 * (e.y[j] * e.y[j] + e.y[j - 1] * e.y[j - 1]) * (e.x[j] - e.x[j - 1]);
    EXPECT_NEAR(std::sqrt(integral), a.rms_error_after(), 1e-9 * a.rms_error_after());
  }
}

TEST_F(PeakFilterPage, NyquistCircleAndBandsAgreeWithTheMargins) {
  Page page;
  ASSERT_TRUE(BuildPeakFilterPage(result_, &request_, &page).ok());
  const double sigma = result_.circle_sigma(), r_m = result_.circle_radius();
  for (const v1::PeakFilterAxis& a : result_.axes()) {
    SCOPED_TRACE(a.name());
    const Figure& f = FindFigure(page, "nyquist-" + a.name());
    EXPECT_TRUE(f.equal_aspect);
    // (7.20): min_k |L + sigma| - r_m of the drawn curve is the plugin's circle distance.
    for (const auto& [name, margins] :
         {std::pair{"L before", &a.before()}, std::pair{"L after", &a.after()}}) {
      const Series& l = FindSeries(f, name);
      double distance = INFINITY;
      for (std::size_t k = 0; k < l.x.size(); ++k)
        distance = std::min(distance, std::hypot(l.x[k] + sigma, l.y[k]) - r_m);
      EXPECT_NEAR(distance, margins->siso().circle_distance(), 1e-9) << name;
    }
    // Every drawn band circle keeps -1 outside by at least the clearance the plugin reports
    // (the drawn circles are a subset of the band's grid points).
    const Series& bands = FindSeries(f, "Gershgorin bands after");
    int circles = 0;
    for (std::size_t start = 0; start < bands.x.size();) {
      std::size_t end = start;
      while (end < bands.x.size() && !std::isnan(bands.x[end])) ++end;
      double cx = 0, cy = 0;
      const std::size_t n = end - start - 1;  // the first point repeats as the last
      for (std::size_t j = start; j < start + n; ++j) {
        cx += bands.x[j] / n;
        cy += bands.y[j] / n;
      }
      const double radius = std::hypot(bands.x[start] - cx, bands.y[start] - cy);
      EXPECT_GE(std::hypot(1.0 + cx, cy) - radius, a.after().gershgorin_clearance() - 1e-9);
      ++circles;
      start = end + 1;
    }
    EXPECT_GT(circles, 5);
    EXPECT_LE(circles, 60);
  }
}

TEST_F(PeakFilterPage, WithoutTheRequestTheLoopFiguresSaySo) {
  Page page;
  ASSERT_TRUE(BuildPeakFilterPage(result_, nullptr, &page).ok());
  const v1::PeakFilterAxis& a = result_.axes(0);
  EXPECT_NE(FindFigure(page, "nyquist-" + a.name()).missing.find("--request"), std::string::npos);
  EXPECT_NE(FindFigure(page, "sensitivity-" + a.name()).missing.find("--request"),
            std::string::npos);
  // What the result carries is still drawn: the error after, the filters' Bode plots.
  EXPECT_TRUE(FindFigure(page, "error-" + a.name()).missing.empty());
  EXPECT_EQ(FindFigure(page, "filters-bode").series.size(), 2u * result_.axes_size());
}

TEST_F(PeakFilterPage, AWrongRequestIsNamed) {
  v1::PeakFilterRequest other = request_;
  other.mutable_plant()->mutable_freq_hz()->RemoveLast();
  Page page;
  Status s = BuildPeakFilterPage(result_, &other, &page);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.field().rfind("--request.plant", 0), 0u) << s.ToString();
}

// ---- resonant_filter ------------------------------------------------------------------------

// The bundled request omits the spectra (to keep its result small); the page draws them either
// way, from the result or computed from the request.
void OmitSpectra(v1::ResonantFilterRequest* r) { r->set_omit_spectra(true); }
void KeepSpectra(v1::ResonantFilterRequest* r) { r->set_omit_spectra(false); }

class ResonantFilterPage : public ::testing::TestWithParam<bool> {};

TEST_P(ResonantFilterPage, CaseFiguresAgreeWithThePlugin) {
  const bool omit_spectra = GetParam();
  v1::ResonantFilterRequest request;
  v1::ResonantFilterResult result;
  Design("resonant_filter", "resonant_filter_request.json", &request, &result,
         omit_spectra ? &OmitSpectra : &KeepSpectra);
  ASSERT_EQ(result.cases(0).error_after_m_size() == 0, omit_spectra);
  Page page;
  ASSERT_TRUE(BuildResonantFilterPage(result, &request, &page).ok());
  const Figure& error = FindFigure(page, "error");
  const Figure& stroke = FindFigure(page, "stroke");
  const Figure& modulus = FindFigure(page, "modulus");
  for (const v1::ResonantCaseResult& c : result.cases()) {
    SCOPED_TRACE(c.name());
    EXPECT_NEAR(Max(FindSeries(error, c.name() + " after").y), c.worst_error_after_m(),
                1e-9 * c.worst_error_after_m());
    EXPECT_NEAR(Max(FindSeries(error, c.name() + " before").y), c.worst_error_before_m(),
                1e-9 * c.worst_error_before_m());
    EXPECT_NEAR(Max(FindSeries(stroke, c.name() + " before").y), c.stroke_before_m(),
                1e-9 * c.stroke_before_m());
    EXPECT_NEAR(Max(FindSeries(stroke, c.name() + " after").y), c.stroke_after_m(),
                1e-9 * c.stroke_after_m());
    EXPECT_NEAR(Min(FindSeries(modulus, c.name() + " after |1 + L|").y), c.modulus_margin_after(),
                1e-9);
    EXPECT_NEAR(Min(FindSeries(modulus, c.name() + " before |1 + G|").y), c.modulus_margin_before(),
                1e-9);
  }
  ASSERT_FALSE(stroke.lines.empty());
  EXPECT_EQ(stroke.lines[0].at, result.stroke_limit_m());
}

INSTANTIATE_TEST_SUITE_P(Report, ResonantFilterPage, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "omit_spectra" : "spectra"; });

TEST(ResonantFilterPageAlone, ModulusNeedsTheRequest) {
  v1::ResonantFilterRequest request;
  v1::ResonantFilterResult result;
  Design("resonant_filter", "resonant_filter_request.json", &request, &result, &KeepSpectra);
  Page page;
  ASSERT_TRUE(BuildResonantFilterPage(result, nullptr, &page).ok());
  EXPECT_FALSE(FindFigure(page, "modulus").missing.empty());
  EXPECT_TRUE(FindFigure(page, "error").missing.empty());  // the result's spectra
}

// ---- mode_shape -----------------------------------------------------------------------------

TEST(ModeShapePage, LociDistancesAgreeWithThePlugin) {
  v1::ModeShapeRequest request;
  v1::ModeShapeResult result;
  Design("mode_shape", "mode_shape_request.json", &request, &result);
  Page page;
  ASSERT_TRUE(BuildModeShapePage(result, &request, &page).ok());
  const Figure& loci = FindFigure(page, "loci");
  const auto distance = [&](const std::string& group) {
    double d = INFINITY;
    int count = 0;
    for (const Series& s : loci.series) {
      if (s.group != group) continue;
      ++count;
      for (std::size_t k = 0; k < s.x.size(); ++k) d = std::min(d, std::hypot(1 + s.x[k], s.y[k]));
    }
    EXPECT_EQ(count, 2) << group;  // a 2 x 2 loop: two loci
    return d;
  };
  EXPECT_NEAR(distance("no notches"), result.loci_distance_before(), 1e-9);
  EXPECT_NEAR(distance("directional notches"), result.loci_distance_after(), 1e-9);
  EXPECT_NEAR(distance("one notch per loop per mode"), result.loci_distance_conventional(), 1e-9);
  for (int i = 0; i < result.modes_size(); ++i) {
    // The first column of H T_in carries the mode: at its frequency it is well above the
    // other (H 22; the other column keeps only the background of the other modes).
    const Figure& f = FindFigure(page, "columns-mode" + std::to_string(i + 1));
    const Series& first = FindSeries(f, "1 (along the mode shape)");
    const Series& second = FindSeries(f, "2");
    std::size_t k = 0;
    for (std::size_t j = 0; j < first.x.size(); ++j) {
      if (std::abs(first.x[j] - result.modes(i).frequency_hz()) <
          std::abs(first.x[k] - result.modes(i).frequency_hz()))
        k = j;
    }
    EXPECT_GT(first.y[k], 2 * second.y[k]) << "mode " << i + 1;
  }
}

// ---- analysis -------------------------------------------------------------------------------

TEST(AnalysisPage, NyquistAndRgaAgreeWithThePlugin) {
  v1::AnalysisRequest request;
  v1::AnalysisResult result;
  Design("analysis", "analysis_request.json", &request, &result);
  Page page;
  ASSERT_TRUE(BuildAnalysisPage(result, &request, &page).ok());
  for (int l = 0; l < result.loops_size(); ++l) {
    const Figure& f = FindFigure(page, "nyquist-" + std::to_string(l + 1));
    const Series& curve = f.series[1];
    double distance = INFINITY;
    for (std::size_t k = 0; k < curve.x.size(); ++k)
      distance = std::min(distance, std::hypot(curve.x[k] + result.circle_sigma(), curve.y[k]) -
                                        result.circle_radius());
    EXPECT_NEAR(distance, result.loops(l).circle_distance(), 1e-9) << l;
  }
  // The RGA at the first grid point, as the result tabulates it (its default frequencies start
  // there).
  ASSERT_GT(result.rga_size(), 0);
  ASSERT_EQ(result.rga(0).frequency_hz(), result.freq_hz(0));
  const Figure& rga = FindFigure(page, "rga");
  const v1::ComplexMatrix& m = result.rga(0).rga();
  EXPECT_NEAR(FindSeries(rga, "Lambda_11").y[0], std::hypot(m.re(0), m.im(0)), 1e-9);
  EXPECT_NEAR(FindSeries(rga, "Lambda_12").y[0], std::hypot(m.re(1), m.im(1)), 1e-9);
}

// ---- ilc run --------------------------------------------------------------------------------

TEST(IlcRunPage, TheLastTraceIsTheLastTrial) {
  const std::string out =
      ::testing::TempDir() + "report_ilc_run_" + std::to_string(::getpid()) + ".json";
  const std::string command =
      std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune-sim ilc --local --plant-file " +
      kExamples + "suspended_beam.json --trials 5 --structure full --out " + out + " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  v1::IlcSimRun run;
  ASSERT_TRUE(ReadJsonFile(out, &run).ok());
  fs::remove(out);
  Page page;
  ASSERT_TRUE(BuildIlcRunPage(run, &page).ok());
  const Figure& traces = FindFigure(page, "error-traces");
  ASSERT_TRUE(traces.missing.empty()) << traces.missing;
  for (int o = 0; o < run.outputs_size(); ++o) {
    for (const auto& [suffix, trial] : {std::pair{", trial 0", 0}, std::pair{", trial 5", 5}}) {
      const Series& s = FindSeries(traces, run.outputs(o) + suffix);
      double sum = 0;
      for (double v : s.y) sum += v * v;
      EXPECT_NEAR(std::sqrt(sum / s.y.size()), run.trials(trial).rms_on_sample(o),
                  1e-12 * run.trials(trial).rms_on_sample(o));
    }
  }
  const Figure& rms = FindFigure(page, "rms");
  EXPECT_TRUE(rms.y[0].log);
  EXPECT_EQ(rms.series[0].y.size(), 6u);
}

// ---- the outcome ---------------------------------------------------------------------------

TEST(Outcome, IsReadFromAnyMessageWithADesignOutcome) {
  // Every result message carries its DesignOutcome as field 100; the page reads it from there.
  v1::PeakFilterResult entry;
  EXPECT_FALSE(ViewOutcome(entry).present);
  v1::DesignOutcome* o = entry.mutable_outcome();
  o->set_feasible(false);
  o->set_explanation("circle (7.20) fails at 25 Hz: lower g_m");
  o->mutable_solver()->set_solver("native");
  o->mutable_solver()->set_termination("infeasible");
  o->mutable_solver()->set_iterations(12);
  v1::Metric* rms = o->add_metrics();
  rms->set_name("error_rms");
  rms->set_scope("x");
  rms->set_unit("m");
  rms->set_before(2e-6);
  rms->set_after(1.5e-6);
  rms->set_better(v1::Metric::LOWER);
  v1::Metric* margin = o->add_metrics();
  margin->set_name("modulus_margin_db");
  margin->set_unit("dB");
  margin->set_before(-6.0);
  margin->set_after(-7.5);
  margin->set_better(v1::Metric::HIGHER);
  const OutcomeView view = ViewOutcome(entry);
  EXPECT_TRUE(view.present);
  EXPECT_FALSE(view.feasible);
  EXPECT_EQ(view.explanation, o->explanation());
  EXPECT_EQ(view.solver, "Solver: native, infeasible, 12 iterations");
  ASSERT_EQ(view.metrics.rows.size(), 2u);
  EXPECT_EQ(view.metrics.rows[0], (std::vector<std::string>{"error_rms", "x", "2e-06", "1.5e-06",
                                                            "m", "-25.0 %", "better"}));
  EXPECT_EQ(view.metrics.rows[1], (std::vector<std::string>{"modulus_margin_db", "design", "-6",
                                                            "-7.5", "dB", "-1.5 dB", "worse"}));
}

// ---- the page and the files -----------------------------------------------------------------

std::string Base64Decode(const std::string& in) {
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : in) {
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* p = std::strchr(alphabet, c);
    if (c == '=' || p == nullptr) break;
    buffer = (buffer << 6) | static_cast<unsigned>(p - alphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  return out;
}

TEST(PageHtml, HoldsTheDataExactlyAndNothingOutside) {
  Page page;
  page.title = "a </script> title";
  Figure f;
  f.id = "f";
  f.series.push_back({});
  f.series[0].name = "s";
  f.series[0].x = {1.0, 2.0, 3.0};
  f.series[0].y = {0.1, -1.0 / 3.0, 5e-324};
  page.sections.push_back(Section{"s", "", {}, {f}});
  const std::string html = PageHtml(page);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("a </script> title"), std::string::npos);  // escaped
  // The y array: the second of the "arrays" list, 24 bytes of little-endian doubles.
  const std::size_t at = html.find("\"arrays\":[");
  ASSERT_NE(at, std::string::npos);
  std::size_t q = html.find('"', html.find('"', at + 10) + 1);  // past the x array
  q = html.find('"', q + 1);
  const std::string encoded = html.substr(q + 1, html.find('"', q + 1) - q - 1);
  const std::string bytes = Base64Decode(encoded);
  ASSERT_EQ(bytes.size(), 24u);
  double y[3];
  std::memcpy(y, bytes.data(), 24);
  EXPECT_EQ(y[0], 0.1);
  EXPECT_EQ(y[1], -1.0 / 3.0);
  EXPECT_EQ(y[2], 5e-324);
}

TEST(ResultFile, TheKindIsToldFromTheFields) {
  EXPECT_EQ(*TopLevelKeys(R"({"a": {"b": [1, "}"]}, "c\"d": 2, "e": "x"})"),
            (std::vector<std::string>{"a", "c\\\"d", "e"}));
  const std::string dir = ::testing::TempDir();
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + name) << text;
    return dir + name;
  };
  StatusOr<LoadedResult> run =
      LoadResult({write("r1.json", R"({"trials": [], "parameter_names": []})"), "", ""});
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_STREQ(run->kind->name, "ilc_run");
  StatusOr<LoadedResult> empty = LoadResult({write("r2.json", "{}"), "", ""});
  EXPECT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("--plugin"), std::string::npos);
  StatusOr<LoadedResult> unknown = LoadResult({write("r3.json", R"({"no_such": 1})"), "", ""});
  EXPECT_FALSE(unknown.ok());
  StatusOr<LoadedResult> told = LoadResult({write("r4.json", "{}"), "", "mode_shape"});
  ASSERT_TRUE(told.ok()) << told.status().ToString();
  EXPECT_STREQ(told->kind->name, "mode_shape");
}

TEST(FleetPage, LinksEveryMachineThatRan) {
  v1::PeakFilterRequest request;
  v1::PeakFilterResult result;
  Design("peak_filter", "peak_filter_request.json", &request, &result);
  const fs::path dir = fs::path(::testing::TempDir()) / ("fleet_" + std::to_string(::getpid()));
  fs::create_directories(dir / "m1");
  ASSERT_TRUE(WriteJsonFile((dir / "m1" / "result.json").string(), result).ok());
  v1::FleetIndex index;
  index.set_plugin("peak_filter");
  v1::FleetEntry* m1 = index.add_machines();
  m1->set_machine_id("stage/1");
  m1->set_result("m1/result.json");
  m1->mutable_outcome()->set_feasible(true);
  v1::Metric* metric = m1->mutable_outcome()->add_metrics();
  metric->set_name("error_rms");
  metric->set_scope("x");
  metric->set_before(2.0);
  metric->set_after(1.0);
  v1::FleetEntry* m2 = index.add_machines();
  m2->set_machine_id("stage-2");
  m2->mutable_status()->set_code(v1::Status::UNAVAILABLE);
  m2->mutable_status()->set_message("no FRF measured");
  ASSERT_TRUE(WriteJsonFile((dir / "index.json").string(), index).ok());
  std::vector<std::string> written;
  const fs::path out = dir / "pages" / "index.html";
  fs::create_directories(out.parent_path());
  Status s = WriteFleetReport(dir.string(), out.string(), &written);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(written.size(), 2u);  // one machine page and the index
  EXPECT_TRUE(fs::exists(dir / "pages" / "stage_1.html"));
  std::ifstream in(out);
  std::stringstream html;
  html << in.rdbuf();
  EXPECT_NE(html.str().find("href=\"stage_1.html\""), std::string::npos);
  EXPECT_NE(html.str().find("not run: no FRF measured"), std::string::npos);
  EXPECT_NE(html.str().find("2 -&gt; 1"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace servotune::report
