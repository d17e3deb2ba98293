// The CLI with measurement files: `servotune convert` between every FRF format (round trips
// exact), `analyze` reading UFF58 and .mat inputs to the same result as JSON, `design` taking a
// binary request (.pb) to the same result as its JSON, and malformed files rejected with exit
// code 2 naming the record and field.
#include <google/protobuf/util/field_comparator.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/analysis.pb.h"
#include "servotune/v1/common.pb.h"

namespace servotune {
namespace {

namespace fs = std::filesystem;

const std::string kCli = std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune";
const std::string kExamples = std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/";

struct CliRun {
  int code;
  std::string output;  // stdout and stderr
};

CliRun Execute(const std::string& command) {
  CliRun run{0, ""};
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0;)
    run.output.append(buffer, n);
  const int status = ::pclose(pipe);
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

// A command that runs plugins, with the build's plugin directory.
CliRun Cli(const std::string& arguments) {
  return Execute(kCli + " " + arguments + " --plugin-dir " + SERVOTUNE_PLUGIN_DIR);
}
CliRun Convert(const std::string& arguments) { return Execute(kCli + " convert " + arguments); }

std::string Text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ConvertCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("convert_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(ConvertCli, EveryLosslessFormatRoundTripsExactly) {
  const std::string plant = kExamples + "plant_2x2.json";
  v1::FrequencyResponse original;
  ASSERT_TRUE(ReadJsonFile(plant, &original).ok());
  for (const char* to : {"pb", "csv", "uff58b", "mat", "mat73"}) {
    SCOPED_TRACE(to);
    const std::string ext = std::string(to) == "uff58b"  ? "uff"
                            : std::string(to) == "mat73" ? "mat"
                                                         : to;
    const std::string mid = Path(std::string("plant_") + to + "." + ext);
    CliRun there = Convert(plant + " --out " + mid + " --to " + to);
    ASSERT_EQ(there.code, 0) << there.output;
    CliRun back = Convert(mid + " --out " + Path(std::string("back_") + to + ".json"));
    ASSERT_EQ(back.code, 0) << back.output;
    v1::FrequencyResponse round;
    ASSERT_TRUE(ReadJsonFile(Path(std::string("back_") + to + ".json"), &round).ok());
    ASSERT_EQ(round.freq_hz_size(), original.freq_hz_size());
    for (int k = 0; k < original.freq_hz_size(); ++k)
      ASSERT_EQ(round.freq_hz(k), original.freq_hz(k));
    for (int i = 0; i < original.re_size(); ++i) {
      ASSERT_EQ(round.re(i), original.re(i)) << i;
      ASSERT_EQ(round.im(i), original.im(i)) << i;
    }
  }
}

TEST_F(ConvertCli, AnalyzeReadsUffAndMatToTheSameResult) {
  ASSERT_EQ(Convert(kExamples + "plant_2x2.json --out " + Path("plant.uff") + " --to uff58b").code,
            0);
  ASSERT_EQ(Convert(kExamples + "controller_2x2.json --out " + Path("controller.mat")).code, 0);
  CliRun json = Cli("analyze --plant " + kExamples + "plant_2x2.json --controller " + kExamples +
                    "controller_2x2.json --out " + Path("json.json"));
  ASSERT_EQ(json.code, 0) << json.output;
  CliRun files = Cli("analyze --plant " + Path("plant.uff") + " --controller " +
                     Path("controller.mat") + " --out " + Path("files.json"));
  ASSERT_EQ(files.code, 0) << files.output;
  // The same numbers; only the loop names differ (a UFF file names DOFs, "1", not "y1").
  v1::AnalysisResult from_json, from_files;
  ASSERT_TRUE(ReadJsonFile(Path("json.json"), &from_json).ok());
  ASSERT_TRUE(ReadJsonFile(Path("files.json"), &from_files).ok());
  for (v1::AnalysisResult* r : {&from_json, &from_files}) {
    for (v1::LoopAnalysis& loop : *r->mutable_loops()) loop.clear_name();
    // The names are in the report and the per-loop metrics' scope too.
    r->mutable_outcome()->clear_report();
    for (v1::Metric& m : *r->mutable_outcome()->mutable_metrics()) m.clear_scope();
  }
  // NaN equal to NaN: an analysis' metrics have no "before" (common.proto Metric).
  google::protobuf::util::DefaultFieldComparator nan_equal;
  nan_equal.set_treat_nan_as_equal(true);
  google::protobuf::util::MessageDifferencer differencer;
  differencer.set_field_comparator(&nan_equal);
  EXPECT_TRUE(differencer.Compare(from_json, from_files));
}

TEST_F(ConvertCli, DesignTakesABinaryRequest) {
  CliRun pb = Convert(kExamples + "analysis_request.json --out " + Path("request.pb") +
                      " --type AnalysisRequest");
  ASSERT_EQ(pb.code, 0) << pb.output;
  EXPECT_LT(fs::file_size(Path("request.pb")),
            fs::file_size(kExamples + "analysis_request.json") / 2);
  CliRun json = Cli("design analysis --local --request " + kExamples +
                    "analysis_request.json --out " + Path("from_json.json"));
  ASSERT_EQ(json.code, 0) << json.output;
  CliRun binary = Cli("design analysis --local --request " + Path("request.pb") + " --out " +
                      Path("from_pb.json"));
  ASSERT_EQ(binary.code, 0) << binary.output;
  EXPECT_TRUE(Text(Path("from_pb.json")) == Text(Path("from_json.json")));
  std::ofstream(Path("broken.pb")) << "not a protobuf \xff\xff\xff";
  CliRun broken = Cli("design analysis --local --request " + Path("broken.pb"));
  EXPECT_EQ(broken.code, 2) << broken.output;
}

TEST_F(ConvertCli, MalformedFilesExitTwoNamingRecordAndField) {
  const std::string uff = std::string(FORMATS_DATA) + "/uff/";
  CliRun type = Convert(uff + "bad_function_type.uff --out " + Path("x.json"));
  EXPECT_EQ(type.code, 2);
  EXPECT_NE(type.output.find("dataset58[2].record6.field1"), std::string::npos) << type.output;
  CliRun nan = Cli("analyze --plant " + uff + "bad_nan.uff --controller " + kExamples +
                   "controller_2x2.json");
  EXPECT_EQ(nan.code, 2);
  EXPECT_NE(nan.output.find("plant.dataset58[1].record12"), std::string::npos) << nan.output;
  CliRun var = Convert(std::string(FORMATS_DATA) + "/mat/v5_plain.mat --out " + Path("y.json"));
  EXPECT_EQ(var.code, 2);
  EXPECT_NE(var.output.find("--var"), std::string::npos) << var.output;
  CliRun named =
      Convert(std::string(FORMATS_DATA) + "/mat/v5_plain.mat --var H,f --out " + Path("y.json"));
  EXPECT_EQ(named.code, 0) << named.output;
}

}  // namespace
}  // namespace servotune
