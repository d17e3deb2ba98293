// The example plugin through `servotune design example --local`: the modulus margin of
// L(s) = k / (s (s + a)) against the minimum of |1 + L(j w)| computed here from the formula, and
// the CLI's verdict (exit 0 / 3 / 2) from the result's DesignOutcome.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "servotune/sdk/json.h"
#include "servotune/v1/example.pb.h"

namespace servotune {
namespace {

constexpr double kPi = 3.14159265358979323846;
const double kGain = std::pow(2 * kPi * 30, 2), kPole = 2 * kPi * 20;  // k [rad^2/s^2], a [rad/s]

// L on 400 log-spaced points from 1 Hz to 1 kHz, n_out x n_in.
v1::ExampleRequest Request(double bound, int outputs = 1) {
  v1::ExampleRequest request;
  v1::FrequencyResponse* loop = request.mutable_loop();
  loop->set_outputs(static_cast<uint32_t>(outputs));
  loop->set_inputs(1);
  for (int k = 0; k < 400; ++k) {
    const double f = std::pow(10.0, 3.0 * k / 399);
    const std::complex<double> s(0, 2 * kPi * f), l = kGain / (s * (s + kPole));
    loop->add_freq_hz(f);
    for (int o = 0; o < outputs; ++o) {
      loop->add_re(l.real());
      loop->add_im(l.imag());
    }
  }
  request.set_min_modulus_margin(bound);
  return request;
}

// min_k |1 + L(j w_k)| on the same grid, from the formula.
double ModulusMargin(const v1::ExampleRequest& request) {
  double m = std::numeric_limits<double>::infinity();
  for (double f : request.loop().freq_hz()) {
    const std::complex<double> s(0, 2 * kPi * f);
    m = std::min(m, std::abs(1.0 + kGain / (s * (s + kPole))));
  }
  return m;
}

struct CliRun {
  int exit_code;
  std::string out, err;
  v1::ExampleResult result;
};

CliRun Design(const std::string& name, const v1::ExampleRequest& request) {
  // Per process: other worktrees on the machine run the same test.
  const std::string base =
      ::testing::TempDir() + "servotune_example_" + std::to_string(getpid()) + "_" + name;
  EXPECT_TRUE(WriteJsonFile(base + ".json", request).ok());
  const int rc = std::system((std::string(SERVOTUNE_BINARY_DIR) +
                              "/bin/servotune design example --local --plugin-dir " +
                              SERVOTUNE_PLUGIN_DIR + " --request " + base + ".json --out " + base +
                              "_result.json > " + base + ".out 2> " + base + ".err")
                                 .c_str());
  CliRun run{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, "", "", {}};
  for (auto [file, text] : {std::pair{".out", &run.out}, std::pair{".err", &run.err}}) {
    std::ifstream in(base + file);
    std::stringstream ss;
    ss << in.rdbuf();
    *text = ss.str();
  }
  (void)ReadJsonFile(base + "_result.json", &run.result);
  for (const char* file : {".json", "_result.json", ".out", ".err"})
    std::remove((base + file).c_str());
  return run;
}

TEST(ExamplePlugin, MeetsTheBoundWithTheMarginOfTheFormula) {
  const v1::ExampleRequest request = Request(0.3);
  const double expected = ModulusMargin(request);
  ASSERT_GT(expected, 0.3);  // the loop of this test: about 0.6
  ASSERT_LT(expected, 0.9);
  const CliRun run = Design("feasible", request);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NEAR(run.result.margins().modulus_margin(), expected, 1e-12);
  EXPECT_TRUE(run.result.outcome().feasible());
  ASSERT_EQ(run.result.outcome().metrics_size(), 1);
  EXPECT_NEAR(run.result.outcome().metrics(0).after(), expected, 1e-12);
  EXPECT_EQ(run.out, run.result.outcome().report());
  EXPECT_NE(run.out.find("bound 0.300"), std::string::npos) << run.out;
}

TEST(ExamplePlugin, BelowTheBoundExitsThreeWithWhatToRelax) {
  const CliRun run = Design("infeasible", Request(0.9));
  EXPECT_EQ(run.exit_code, 3) << run.err;
  EXPECT_FALSE(run.result.outcome().feasible());
  EXPECT_NE(run.err.find("relax min_modulus_margin"), std::string::npos) << run.err;
}

TEST(ExamplePlugin, BadInputExitsTwoNamingTheField) {
  EXPECT_EQ(Design("two_outputs", Request(0.3, 2)).exit_code, 2);
  const CliRun bound = Design("bound", Request(1.5));
  EXPECT_EQ(bound.exit_code, 2);
  EXPECT_NE(bound.err.find("min_modulus_margin: 1.5 is not in (0, 1]"), std::string::npos)
      << bound.err;
}

}  // namespace
}  // namespace servotune
