// The multirate_ff designs through a real servotuned over DDS (loopback, a domain of its own) are
// the --local ones byte for byte (the CLI's JSON), bad input comes back naming the field while the
// server keeps serving, and servotune-sim multirate-ff gives the same machine runs either way.
#include <gtest/gtest.h>

#include <cstdlib>

#include "harness.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/multirate_ff.pb.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;

std::string Example(const std::string& name) {
  return std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/" + name;
}

TEST(MultirateFfThroughServer, SameAsLocalAndBadInputNamed) {
  if (!HavePlugin("multirate_ff")) GTEST_SKIP() << "servotune_multirate_ff.so not built";
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  TempDir dir;
  ServerProcess server(dir);
  server.Start();
  for (const std::string name : {"multirate_ff_table21.json", "multirate_ff_two_inertia.json"}) {
    CliRun remote = RunCli(dir, {"design", "multirate_ff", "--request", Example(name), "--server",
                                 "--wait", "--out", dir.File("remote.json"), "--timeout-s", "60"});
    ASSERT_EQ(remote.exit_code, 0) << remote.err << server.Log();
    CliRun local = RunCli(dir, {"design", "multirate_ff", "--request", Example(name), "--local",
                                "--out", dir.File("local.json"), "--plugin-dir", PluginDir()});
    ASSERT_EQ(local.exit_code, 0) << local.err;
    const std::string json = ReadFile(dir.File("remote.json"));
    EXPECT_EQ(json, ReadFile(dir.File("local.json"))) << name;
    // The CLI prints the outcome's report.
    EXPECT_NE(local.out.find("best:"), std::string::npos) << local.out;
    EXPECT_EQ(remote.out, local.out);
    v1::MultirateFfResult result;
    ASSERT_TRUE(ParseJson(json, &result).ok());
    EXPECT_TRUE(result.outcome().feasible());
  }
  // A sample time the model does not allow: exit 2, the field named, the server still serving.
  v1::MultirateFfRequest bad;
  ASSERT_TRUE(ReadJsonFile(Example("multirate_ff_table21.json"), &bad).ok());
  bad.set_sample_time_s(0.02);
  ASSERT_TRUE(WriteJsonFile(dir.File("bad.json"), bad).ok());
  CliRun refused = RunCli(dir, {"design", "multirate_ff", "--request", dir.File("bad.json"),
                                "--server", "--wait", "--timeout-s", "60"});
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("sample_time_s"), std::string::npos) << refused.err;
  // servotune-sim multirate-ff: the machine runs, local and through the server, are equal.
  std::map<std::string, v1::MultirateFfSimRun> runs;
  for (const std::string mode : {"local", "server"}) {
    std::vector<std::string> argv = {
        BinDir() + "/servotune-sim",          "multirate-ff", "--request",
        Example("multirate_ff_table21.json"), "--" + mode,    "--out",
        dir.File(mode + "-sim.json")};
    if (mode == "local") argv.insert(argv.end(), {"--plugin-dir", PluginDir()});
    auto sim = ChildProcess::Start(argv, dir.File(mode + ".out"), dir.File(mode + ".err"));
    ASSERT_EQ(sim->Wait(120s), 0) << ReadFile(dir.File(mode + ".out"))
                                  << ReadFile(dir.File(mode + ".err")) << server.Log();
    ASSERT_TRUE(ReadJsonFile(dir.File(mode + "-sim.json"), &runs[mode]).ok());
    std::printf("%s", ReadFile(dir.File(mode + ".out")).c_str());
  }
  ASSERT_EQ(runs["local"].designs_size(), 8);
  EXPECT_EQ(runs["local"].SerializeAsString(), runs["server"].SerializeAsString());
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace servotune::testing
