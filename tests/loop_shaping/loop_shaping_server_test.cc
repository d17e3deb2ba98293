// The loop_shaping plugin through a real servotuned on a loopback DDS domain (the CLI's --server
// path): the result that comes back over the bus is the one the in-process run writes.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <string>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/loop_shaping.pb.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;

TEST(LoopShapingServer, DesignOverTheBusMatchesTheLocalRun) {
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  ASSERT_TRUE(HavePlugin("loop_shaping"));
  TempDir dir;
  ServerProcess server(dir);
  server.Start();
  {
    auto client = bus::DesignClient::Open(bus::BusOptions{}, "loop-shaping-test");
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    auto seen = (*client)->WaitForServer(30s, "loop_shaping");
    ASSERT_TRUE(seen.ok()) << seen.status().ToString() << "\n" << server.Log();
  }
  const std::string request =
      std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/loop_shaping_request.json";
  CliRun remote = RunCli(dir,
                         {"design", "loop_shaping", "--request", request, "--server", "--wait",
                          "--out", dir.File("remote.json"), "--timeout-s", "120"},
                         std::chrono::seconds(150));
  ASSERT_EQ(remote.exit_code, 0) << remote.err << "\n" << server.Log();
  CliRun local = RunCli(dir, {"design", "loop_shaping", "--request", request, "--local", "--out",
                              dir.File("local.json"), "--plugin-dir", PluginDir()});
  ASSERT_EQ(local.exit_code, 0) << local.err;

  v1::LoopShapingResult from_bus, from_local;
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("remote.json")), &from_bus).ok());
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("local.json")), &from_local).ok());
  EXPECT_TRUE(from_bus.outcome().feasible()) << from_bus.outcome().explanation();
  // The same computation in another process: equal to the last bit, timings aside.
  for (v1::LoopShapingResult* r : {&from_bus, &from_local}) {
    r->mutable_outcome()->clear_solver();
    r->mutable_outcome()->clear_report();
    for (v1::LoopShapingDesign* d : {r->mutable_classical(), r->mutable_multivariable()})
      d->clear_riccati();
  }
  EXPECT_EQ(from_bus.SerializeAsString(), from_local.SerializeAsString());
  EXPECT_EQ(from_bus.multivariable().targeted_pole().zeta(),
            from_local.multivariable().targeted_pole().zeta());
  EXPECT_GT(from_bus.multivariable().targeted_pole().zeta(),
            from_bus.classical().targeted_pole().zeta());
  EXPECT_EQ(server.Stop(), 0) << server.Log();
}

}  // namespace
}  // namespace servotune::testing
