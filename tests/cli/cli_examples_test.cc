// The clients judge designs by DesignOutcome alone (issue 13). Two checks:
//
// 1. Before/after: every bundled example (deploy/examples: the `design --local` requests of
//    analysis, peak_filter, mode_shape, resonant_filter, loop_shaping and both of multirate_ff,
//    `analyze` on the 2x2 stage and on the 420 Hz mass, `servotune-sim ilc` on the suspended beam
//    and `servotune-sim multirate-ff` on Table 2.1) and the scan stage's infeasible request run
//    through today's CLI and simulator, and their exit code, stdout and
//    stderr are compared with fixtures/, which capture_fixtures.sh recorded from main at 7171508,
//    before the results carried DesignOutcome (so the expected text is the old clients' output,
//    not this code's). Every number compares to its printed digits; only wall-clock timings
//    (the "12.3 ms" and "0.034 s" of the reports and the time columns of the bisection and CCP
//    tables) are masked.
// 2. The verdict of an outcome the test_noop plugin echoes: infeasible -> exit 3 with the
//    explanation, feasible -> exit 0 with the report printed, no outcome -> exit 0, nothing
//    printed.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::string kSource = SERVOTUNE_SOURCE_DIR;
// Files of this process in the temp dir (other worktrees on the machine run the same tests).
const std::string kTemp = ::testing::TempDir() + "servotune_cli_" + std::to_string(getpid()) + "_";
const std::string kBin = std::string(SERVOTUNE_BINARY_DIR) + "/bin/";

// Removes this process' files at the end of the run.
class RemoveTempFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    const std::filesystem::path prefix(kTemp);
    for (const auto& entry : std::filesystem::directory_iterator(prefix.parent_path())) {
      if (entry.path().filename().string().rfind(prefix.filename().string(), 0) == 0) {
        std::filesystem::remove(entry.path());
      }
    }
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveTempFiles =
    ::testing::AddGlobalTestEnvironment(new RemoveTempFiles);

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

// `command` in the source root (the examples' relative paths are part of what is printed).
CliRun RunInSource(const std::string& command, const std::string& name) {
  const std::string base = kTemp + "examples_" + name;
  const int rc = std::system(
      ("cd " + kSource + " && " + command + " > " + base + ".out 2> " + base + ".err").c_str());
  return CliRun{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, Slurp(base + ".out"), Slurp(base + ".err")};
}

// Wall-clock timings, line by line: "<decimal> ms" / "<decimal> s" in a report, the time column
// of a bisection table row ("   4  3.16e+06  yes  3.16e+06  1e+07    0.0089  s -2.000e-02 ...")
// and of a CCP table row (".. y   48   0.102282    1037      3  converged").
std::string MaskTimings(const std::string& text) {
  static const std::regex seconds(R"(\b\d+\.\d+ (ms|s)\b)");
  static const std::regex bisection_row(
      R"(^(\s+\d+\s+\S+\s+(?:yes|no)\s+\S+\s+\S+\s+)\d+\.\d+(\s+s [+-]))");
  static const std::regex ccp_row(
      R"(^(\s+\d+\s+-?\d\.\d+e[+-]\d+\s.*\s[yn]\s+\d+\s+)\d+\.\d+(\s+\d+\s+\d+\s+\S+)$)");
  std::istringstream in(text);
  std::string masked;
  for (std::string line; std::getline(in, line);) {
    line = std::regex_replace(line, bisection_row, "$1<time>$2");
    line = std::regex_replace(line, ccp_row, "$1<time>$2");
    line = std::regex_replace(line, seconds, "<time> $1");
    masked += line + "\n";
  }
  return masked;
}

struct Example {
  std::string name;     // the fixture's name
  std::string command;  // run in the source root
};

void PrintTo(const Example& example, std::ostream* os) { *os << example.name; }

class BeforeAfter : public ::testing::TestWithParam<Example> {};

TEST_P(BeforeAfter, ExitCodeAndReportAsBeforeTheOutcome) {
  const Example& example = GetParam();
  const std::string fixture = kSource + "/tests/cli/fixtures/" + example.name;
  const CliRun run = RunInSource(example.command, example.name);
  EXPECT_EQ(run.exit_code, std::stoi(Slurp(fixture + ".exit"))) << run.err;
  EXPECT_EQ(MaskTimings(run.out), MaskTimings(Slurp(fixture + ".stdout")));
  EXPECT_EQ(MaskTimings(run.err), MaskTimings(Slurp(fixture + ".stderr")));
  // The masking leaves the figures: a report has them.
  EXPECT_NE(MaskTimings(run.out).find_first_of("0123456789"), std::string::npos);
}

std::vector<Example> Examples() {
  const std::string cli = kBin + "servotune", out = kTemp + "examples_";
  std::vector<Example> examples;
  for (const std::string plugin :
       {"analysis", "peak_filter", "mode_shape", "resonant_filter", "loop_shaping"}) {
    examples.push_back({"design_" + plugin, cli + " design " + plugin +
                                                " --local --request deploy/examples/" + plugin +
                                                "_request.json --out " + out + plugin + ".json"});
  }
  for (const std::string example : {"table21", "two_inertia"}) {
    examples.push_back({"design_multirate_ff_" + example,
                        cli +
                            " design multirate_ff --local --request deploy/examples/multirate_ff_" +
                            example + ".json --out " + out + "multirate_ff_" + example + ".json"});
  }
  examples.push_back({"analyze", cli +
                                     " analyze --plant deploy/examples/plant_2x2.json --controller "
                                     "deploy/examples/controller_2x2.json --out " +
                                     out + "analyze.json"});
  examples.push_back({"analyze_mass_420hz",
                      cli +
                          " analyze --plant deploy/examples/mass_420hz_plant.json --controller "
                          "deploy/examples/mass_420hz_controller.json --out " +
                          out + "analyze_mass_420hz.json"});
  examples.push_back({"sim_ilc_suspended_beam",
                      kBin +
                          "servotune-sim ilc --plant-file deploy/examples/suspended_beam.json "
                          "--trials 20 --structure full --local --out " +
                          out + "ilc_run.json"});
  examples.push_back(
      {"sim_multirate_ff_table21", kBin +
                                       "servotune-sim multirate-ff --local --request "
                                       "deploy/examples/multirate_ff_table21.json --out " +
                                       out + "multirate_ff_run.json"});
  examples.push_back({"design_peak_filter_infeasible",
                      cli + " design peak_filter --local --request " + PEAK_FILTER_DATA +
                          "/peak_filter_request_infeasible.json --out " + out + "infeasible.json"});
  return examples;
}

INSTANTIATE_TEST_SUITE_P(BundledExamples, BeforeAfter, ::testing::ValuesIn(Examples()),
                         [](const ::testing::TestParamInfo<Example>& info) {
                           return info.param.name;
                         });

TEST(MaskTimings, MasksOnlyTimings) {
  EXPECT_EQ(MaskTimings("RMS 1.698e-06 -> 7.022e-07 (-58.7 %), 34.5 ms\n"),
            "RMS 1.698e-06 -> 7.022e-07 (-58.7 %), <time> ms\n");
  EXPECT_EQ(MaskTimings("  total 143.1 ms\n"), "  total <time> ms\n");
  EXPECT_EQ(MaskTimings("in 440 iterations (768 evaluations), 0.0914 s\n"),
            "in 440 iterations (768 evaluations), <time> s\n");
  EXPECT_EQ(MaskTimings("    2  1.00000000e+07  no        1.00000000e+05  1.00000000e+07    "
                        "0.0124  s +1.987e-01  rho 0.544605\n"),
            "    2  1.00000000e+07  no        1.00000000e+05  1.00000000e+07    <time>  s "
            "+1.987e-01  rho 0.544605\n");
  EXPECT_EQ(MaskTimings("    9  -3.3052260582e+00  0.00e+00 +9.851e-04 +9.837e-04  6.517e-01  "
                        "6.400e+01  y   22   0.059795    1410      1  converged\n"),
            "    9  -3.3052260582e+00  0.00e+00 +9.851e-04 +9.837e-04  6.517e-01  6.400e+01  y   "
            "22   <time>    1410      1  converged\n");
  // Not a timing: figures with units, counts, exponents.
  const std::string kept = "f 6.545 Hz: RMS 2.5966 nm, 281 iterations, 9.11 @ 108.04, 1e-07 s\n";
  EXPECT_EQ(MaskTimings(kept), kept);
}

// ---- the verdict of an outcome, through the test_noop echo -------------------------------------

CliRun Noop(const std::string& name, const std::string& request_json) {
  const std::string base = kTemp + "noop_" + name;
  WriteFile(base + ".json", request_json);
  return RunInSource(kBin + "servotune design test_noop --local --plugin-dir " +
                         SERVOTUNE_PLUGIN_DIR + " --request " + base + ".json --out " + base +
                         "_result.json",
                     "noop_" + name);
}

TEST(OutcomeVerdict, InfeasibleExitsThreeWithTheExplanation) {
  const CliRun run = Noop("infeasible", R"({"outcome": {"feasible": false,
      "explanation": "circle fails at 14.6 Hz; relax: smaller margins",
      "report": "the report\n"}})");
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_EQ(run.err,
            "servotune: infeasible: feasible: the design is infeasible: circle fails at 14.6 Hz; "
            "relax: smaller margins\n");
  EXPECT_EQ(run.out, "the report\n");  // written and printed all the same
}

TEST(OutcomeVerdict, FeasiblePrintsTheReport) {
  const CliRun run = Noop("feasible", R"({"data": "aGVsbG8=", "outcome": {"feasible": true,
      "report": "line 1\nline 2\n", "metrics": [{"name": "error_rms", "before": 2, "after": 1,
      "better": "LOWER"}]}})");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, "line 1\nline 2\n");
  EXPECT_EQ(run.err, "");
}

TEST(OutcomeVerdict, AResultWithoutAnOutcomeIsNotJudged) {
  const CliRun run = Noop("none", R"({"data": "aGVsbG8="})");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, "");
}

}  // namespace
