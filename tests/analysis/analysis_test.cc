// The analysis plugin: analytic loops through the whole plugin path, the bundled example through
// the CLI against the SDK called directly, and the bad-input table.
#include "analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/mimo/closed_loop.h"
#include "servotune/sdk/mimo/margins.h"

namespace servotune {
namespace {

const std::string kExamples = std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/";
const std::string kCli = std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune";

// P = diag(1/(s (s + a_l))), C = diag(k_l): L_ll = k_l / (s (s + a_l)), on a dense log grid.
v1::AnalysisRequest AnalyticRequest(const Eigen::Vector2d& k, const Eigen::Vector2d& a) {
  const int n_points = 4000;
  Eigen::ArrayXd f = Eigen::ArrayXd::LinSpaced(n_points, -1.0, 3.0).unaryExpr([](double e) {
    return std::pow(10.0, e);
  });
  frf::Frf p(f, 2, 2), c(f, 2, 2);
  for (int l = 0; l < 2; ++l) {
    const Eigen::ArrayXcd s = std::complex<double>(0, 2.0 * EIGEN_PI) * f;
    p.entry(l, l) = 1.0 / (s * (s + a(l)));
    c.entry(l, l) = Eigen::ArrayXcd::Constant(n_points, k(l));
  }
  v1::AnalysisRequest request;
  frf::ToProto(p, request.mutable_plant());
  frf::ToProto(c, request.mutable_controller());
  return request;
}

TEST(Analysis, AnalyticDiagonalLoopsGiveClosedFormMargins) {
  const Eigen::Vector2d k(400.0, 2500.0), a(10.0, 30.0);
  v1::AnalysisResult result;
  ASSERT_TRUE(analysis::Analyze(AnalyticRequest(k, a), &result).ok());
  ASSERT_EQ(result.loops_size(), 2);
  ASSERT_EQ(result.loci().locus_margins_size(), 2);
  for (int l = 0; l < 2; ++l) {
    // |L| = 1: w^2 (w^2 + a^2) = k^2; PM = 90 deg - atan(w / a); the phase never reaches -180.
    const double w = std::sqrt((-a(l) * a(l) + std::sqrt(std::pow(a(l), 4) + 4 * k(l) * k(l))) / 2);
    const double pm_deg = 90.0 - std::atan(w / a(l)) * 180.0 / EIGEN_PI;
    const auto& m = result.loops(l).margins();
    EXPECT_NEAR(m.gain_crossover_hz(), w / (2 * EIGEN_PI), 1e-6 * w);
    // 1000 points a decade: linear interpolation in log f errs by ~h^2/8 |phase''| ~ 1e-5 deg here
    // (mimo_margins_test holds the SDK to 1e-6 on a 5000-a-decade grid).
    EXPECT_NEAR(m.phase_margin_deg(), pm_deg, 5e-5);
    EXPECT_TRUE(std::isinf(m.gain_margin_db()));
    const auto& all = result.loops(l).all_margins();
    // DM = PM [rad] / w_c: the PM's error over w_c plus the crossover's relative error.
    const double dm_s = pm_deg * EIGEN_PI / 180.0 / w;
    EXPECT_NEAR(all.delay_margin_s(), dm_s, 5e-5 * EIGEN_PI / 180.0 / w + 1e-6 * dm_s);
    EXPECT_TRUE(std::isinf(all.upper_gain_margin_db()) && std::isinf(all.lower_gain_margin_db()));
    EXPECT_FALSE(all.conditionally_stable());
    // A diagonal plant does not interact, and its loci are the two SISO loops: one of the loci
    // has this loop's crossover and phase margin.
    EXPECT_EQ(result.loops(l).max_interaction_index(), 0.0);
    int matching_loci = 0;
    for (const auto& locus : result.loci().locus_margins()) {
      matching_loci += locus.gain_crossovers_hz_size() == 1 &&
                       std::abs(locus.gain_crossovers_hz(0) - w / (2 * EIGEN_PI)) < 1e-6 * w &&
                       std::abs(locus.phase_margin_deg() - pm_deg) < 5e-5;
    }
    EXPECT_EQ(matching_loci, 1) << "loop " << l;
  }
  for (double lambda : result.interaction_index()) EXPECT_EQ(lambda, 0.0);
  // The loci's distance to -1 is the smaller of the two modulus margins.
  EXPECT_NEAR(result.loci().min_distance_to_minus_one(),
              std::min(result.loops(0).margins().modulus_margin(),
                       result.loops(1).margins().modulus_margin()),
              1e-12);
  EXPECT_TRUE(result.nyquist_stable());
  EXPECT_EQ(result.poles_at_origin(), 2);
}

TEST(Analysis, AnUnstableLoopIsReportedUnstable) {
  // k / (s (s + a)) with a negative a has an open-loop RHP pole the test does not declare: the
  // Nyquist count must come out inconsistent with stability.
  v1::AnalysisResult result;
  ASSERT_TRUE(analysis::Analyze(AnalyticRequest({400.0, 2500.0}, {-10.0, 30.0}), &result).ok());
  EXPECT_FALSE(result.nyquist_stable());
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int RunCommand(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The margins of the bundled example computed straight from the SDK, without the plugin.
std::vector<mimo::LoopMargins> LibraryMargins() {
  v1::FrequencyResponse pp, cp;
  EXPECT_TRUE(ReadJsonFile(kExamples + "plant_2x2.json", &pp).ok());
  EXPECT_TRUE(ReadJsonFile(kExamples + "controller_2x2.json", &cp).ok());
  auto p = frf::FromProto(pp);
  auto c = frf::FromProto(cp);
  EXPECT_TRUE(p.ok() && c.ok());
  auto loop = mimo::LoopGain(*p, *c);
  EXPECT_TRUE(loop.ok());
  std::vector<mimo::LoopMargins> margins;
  for (int l = 0; l < 2; ++l) margins.push_back(*mimo::SisoMargins(*loop, l));
  return margins;
}

void ExpectSameMargins(const v1::AnalysisResult& result,
                       const std::vector<mimo::LoopMargins>& expected) {
  ASSERT_EQ(result.loops_size(), static_cast<int>(expected.size()));
  for (size_t l = 0; l < expected.size(); ++l) {
    const auto& m = result.loops(static_cast<int>(l)).margins();
    EXPECT_DOUBLE_EQ(m.phase_margin_deg(), expected[l].phase_margin_deg) << "loop " << l;
    EXPECT_DOUBLE_EQ(m.gain_margin_db(), expected[l].gain_margin_db) << "loop " << l;
    EXPECT_DOUBLE_EQ(m.modulus_margin(), expected[l].modulus_margin) << "loop " << l;
    EXPECT_DOUBLE_EQ(m.gain_crossover_hz(), expected[l].gain_crossings.at(0).freq_hz);
    EXPECT_DOUBLE_EQ(m.phase_crossover_hz(), expected[l].phase_crossover_hz);
  }
}

TEST(Analysis, BundledExampleThroughTheCliMatchesTheLibrary) {
  const std::string out = testing::TempDir() + "analysis_cli_result.json";
  std::filesystem::remove(out);
  ASSERT_EQ(RunCommand(kCli + " analyze --plant " + kExamples + "plant_2x2.json --controller " +
                       kExamples + "controller_2x2.json --out " + out + " > /dev/null"),
            0);
  v1::AnalysisResult from_cli;
  ASSERT_TRUE(ParseJson(Slurp(out), &from_cli).ok());
  // The JSON keeps the proto field names.
  EXPECT_NE(Slurp(out).find("\"phase_margin_deg\""), std::string::npos);
  const auto expected = LibraryMargins();
  ExpectSameMargins(from_cli, expected);
  // The example is built to have loop 1's 99 Hz mode too close to -1 for the 0.5 circle.
  EXPECT_FALSE(from_cli.loci().outside_circle());
  EXPECT_GT(from_cli.loci().min_distance_hz(), 95.0);
  EXPECT_LT(from_cli.loci().min_distance_hz(), 110.0);

  // The same request as a design request, in-process.
  const std::string out2 = testing::TempDir() + "analysis_design_result.json";
  ASSERT_EQ(RunCommand(kCli + " design analysis --local --request " + kExamples +
                       "analysis_request.json --out " + out2),
            0);
  v1::AnalysisResult from_design;
  ASSERT_TRUE(ParseJson(Slurp(out2), &from_design).ok());
  ExpectSameMargins(from_design, expected);
}

TEST(Analysis, CliExitCodes) {
  EXPECT_EQ(RunCommand(kCli + " analyze --plant /nonexistent.json --controller x 2> /dev/null"), 2);
  EXPECT_EQ(RunCommand(kCli + " analyze --bogus 2> /dev/null"), 2);
  EXPECT_EQ(RunCommand(kCli + " design no_such_plugin --local --request " + kExamples +
                       "analysis_request.json 2> /dev/null"),
            2);
}

struct BadInput {
  const char* what;
  void (*mutate)(v1::AnalysisRequest*);
  const char* field;
};

TEST(Analysis, BadInputIsRejectedNamingTheField) {
  const BadInput cases[] = {
      {"no plant", [](v1::AnalysisRequest* r) { r->clear_plant(); }, "plant"},
      {"NaN in the plant", [](v1::AnalysisRequest* r) { r->mutable_plant()->set_re(7, NAN); },
       "plant.re"},
      {"short im",
       [](v1::AnalysisRequest* r) { r->mutable_controller()->mutable_im()->RemoveLast(); },
       "controller.im"},
      {"non-increasing grid",
       [](v1::AnalysisRequest* r) { r->mutable_plant()->set_freq_hz(5, r->plant().freq_hz(4)); },
       "plant.freq_hz[5]"},
      {"mismatched grids",
       [](v1::AnalysisRequest* r) {
         r->mutable_controller()->set_freq_hz(3, r->controller().freq_hz(3) * (1 + 1e-6));
       },
       "controller.freq_hz[3]"},
      {"RGA frequency outside the grid",
       [](v1::AnalysisRequest* r) { r->add_rga_frequencies_hz(1e6); }, "rga_frequencies_hz[0]"},
      {"negative circle radius", [](v1::AnalysisRequest* r) { r->set_circle_radius(-1); },
       "circle_radius"},
  };
  for (const auto& bad : cases) {
    v1::AnalysisRequest request = AnalyticRequest({400.0, 2500.0}, {10.0, 30.0});
    bad.mutate(&request);
    v1::AnalysisResult result;
    Status s = analysis::Analyze(request, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad.what;
    EXPECT_EQ(s.field().rfind(bad.field, 0), 0u) << bad.what << ": " << s.ToString();
  }
  // A non-square plant.
  v1::AnalysisRequest request = AnalyticRequest({400.0, 2500.0}, {10.0, 30.0});
  frf::Frf p(Eigen::ArrayXd::LinSpaced(10, 1, 10), 2, 3);
  p.values.setOnes();
  frf::ToProto(p, request.mutable_plant());
  v1::AnalysisResult result;
  EXPECT_EQ(analysis::Analyze(request, &result).field(), "plant.inputs");
}

}  // namespace
}  // namespace servotune
