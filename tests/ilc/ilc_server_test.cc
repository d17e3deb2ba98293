// The 20-trial suspended-beam run of servotune-sim through a real servotuned over DDS (loopback, a
// domain of its own) gives the same numbers, bit for bit, as the run with the plugin loaded
// locally.
#include <gtest/gtest.h>

#include <cstdlib>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/ilc.pb.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;

TEST(IlcThroughServer, SameTrialsAsLocal) {
  if (!HavePlugin("ilc")) GTEST_SKIP() << "servotune_ilc.so not built";
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  TempDir dir;
  ServerProcess server(dir);
  server.Start();
  {
    auto client = bus::DesignClient::Open(bus::BusOptions{}, "ilc-test");
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    auto seen = (*client)->WaitForServer(30s, "ilc");
    ASSERT_TRUE(seen.ok()) << seen.status().ToString() << "\n" << server.Log();
    ASSERT_NE(seen->FindPlugin("ilc"), nullptr) << server.Log();
  }
  const std::string beam =
      std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/suspended_beam.json";
  const std::vector<std::string> common = {BinDir() + "/servotune-sim",
                                           "ilc",
                                           "--plant-file",
                                           beam,
                                           "--trials",
                                           "20",
                                           "--structure",
                                           "full"};
  std::map<std::string, v1::IlcSimRun> runs;
  for (const std::string mode : {"local", "server"}) {
    std::vector<std::string> argv = common;
    argv.insert(argv.end(), {"--" + mode, "--out", dir.File(mode + ".json")});
    if (mode == "local") argv.insert(argv.end(), {"--plugin-dir", PluginDir()});
    auto sim = ChildProcess::Start(argv, dir.File(mode + ".out"), dir.File(mode + ".err"));
    ASSERT_EQ(sim->Wait(120s), 0) << ReadFile(dir.File(mode + ".out"))
                                  << ReadFile(dir.File(mode + ".err")) << server.Log();
    ASSERT_TRUE(ReadJsonFile(dir.File(mode + ".json"), &runs[mode]).ok());
    std::printf("%s", ReadFile(dir.File(mode + ".out")).c_str());
  }
  const v1::IlcSimRun& local = runs["local"];
  const v1::IlcSimRun& remote = runs["server"];
  ASSERT_EQ(local.trials_size(), 21);
  ASSERT_EQ(remote.trials_size(), local.trials_size());
  for (int j = 0; j < local.trials_size(); ++j) {
    const v1::IlcSimTrial& a = local.trials(j);
    const v1::IlcSimTrial& b = remote.trials(j);
    ASSERT_EQ(a.rms_continuous_size(), 2);
    ASSERT_EQ(a.theta_size(), b.theta_size());
    for (int o = 0; o < 2; ++o) {
      EXPECT_EQ(a.rms_continuous(o), b.rms_continuous(o)) << "trial " << j;
      EXPECT_EQ(a.rms_on_sample(o), b.rms_on_sample(o)) << "trial " << j;
    }
    for (int p = 0; p < a.theta_size(); ++p) EXPECT_EQ(a.theta(p), b.theta(p)) << j;
  }
  EXPECT_EQ(local.convergence_value(), remote.convergence_value());
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace servotune::testing
