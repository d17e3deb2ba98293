// The mode_shape plugin through a real servotuned on a loopback DDS domain (the CLI's --server
// path): the result that comes back over the bus is the one the in-process run writes.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/mode_shape.pb.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;

TEST(ModeShapeServer, DesignOverTheBusMatchesTheLocalRun) {
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  ASSERT_TRUE(HavePlugin("mode_shape"));
  TempDir dir;
  ServerProcess server(dir);
  server.Start();
  {
    auto client = bus::DesignClient::Open(bus::BusOptions{}, "mode-shape-test");
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    auto seen = (*client)->WaitForServer(30s, "mode_shape");
    ASSERT_TRUE(seen.ok()) << seen.status().ToString() << "\n" << server.Log();
  }
  const std::string request =
      std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/mode_shape_request.json";
  CliRun remote = RunCli(dir, {"design", "mode_shape", "--request", request, "--server", "--wait",
                               "--out", dir.File("remote.json"), "--timeout-s", "60"});
  ASSERT_EQ(remote.exit_code, 0) << remote.err << "\n" << server.Log();
  CliRun local = RunCli(dir, {"design", "mode_shape", "--request", request, "--local", "--out",
                              dir.File("local.json"), "--plugin-dir", PluginDir()});
  ASSERT_EQ(local.exit_code, 0) << local.err;

  v1::ModeShapeResult from_bus, from_local;
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("remote.json")), &from_bus).ok());
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("local.json")), &from_local).ok());
  ASSERT_EQ(from_bus.modes_size(), 3);
  EXPECT_TRUE(from_bus.outcome().feasible());
  // Deterministic for the seed: the same directions and notches (timings aside).
  ASSERT_EQ(from_local.modes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(from_bus.modes(i).angles_deg(0), from_local.modes(i).angles_deg(0));
    EXPECT_EQ(from_bus.modes(i).notch().zeta_num(), from_local.modes(i).notch().zeta_num());
    EXPECT_EQ(from_bus.modes(i).notch().zeta_den(), from_local.modes(i).notch().zeta_den());
  }
  EXPECT_EQ(from_bus.loci_distance_after(), from_local.loci_distance_after());
  EXPECT_EQ(server.Stop(), 0) << server.Log();
}

}  // namespace
}  // namespace servotune::testing
