// `servotune design peak_filter --server`: servotuned and the CLI as real processes on a loopback
// Cyclone DDS domain of this test's own (tests/integration/harness.h). The design that comes back
// over the bus is the one the CLI computes in-process.
#include <gtest/gtest.h>

#include <cstdlib>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/peak_filter.pb.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;

TEST(PeakFilterServer, DesignOverTheBusEqualsTheLocalDesign) {
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  ASSERT_TRUE(HavePlugin("peak_filter")) << PluginDir();
  TempDir dir;
  ServerProcess server(dir);
  server.Start();
  {
    auto client = bus::DesignClient::Open(bus::BusOptions{}, "peak-filter-test");
    ASSERT_TRUE(client.ok()) << client.status().ToString();
    auto seen = (*client)->WaitForServer(30s, "peak_filter");
    ASSERT_TRUE(seen.ok()) << seen.status().ToString() << "\n" << server.Log();
  }
  const std::string request = std::string(PEAK_FILTER_DATA) + "/peak_filter_request.json";
  CliRun remote = RunCli(dir, {"design", "peak_filter", "--request", request, "--server", "--wait",
                               "--out", dir.File("remote.json"), "--timeout-s", "60"});
  ASSERT_EQ(remote.exit_code, 0) << remote.err << "\n" << server.Log();
  CliRun local = RunCli(dir, {"design", "peak_filter", "--request", request, "--local", "--out",
                              dir.File("local.json"), "--plugin-dir", PluginDir()});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  v1::PeakFilterResult from_server, from_local;
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("remote.json")), &from_server).ok());
  ASSERT_TRUE(ParseJson(ReadFile(dir.File("local.json")), &from_local).ok());
  ASSERT_TRUE(from_server.outcome().feasible());
  ASSERT_EQ(from_server.axes_size(), 1);
  // The same deterministic computation on both sides (only the timings differ).
  EXPECT_EQ(from_server.axes(0).rho(), from_local.axes(0).rho());
  EXPECT_EQ(from_server.axes(0).eta(), from_local.axes(0).eta());
  EXPECT_EQ(from_server.axes(0).alpha(), from_local.axes(0).alpha());
  EXPECT_EQ(from_server.axes(0).filter().discrete().SerializeAsString(),
            from_local.axes(0).filter().discrete().SerializeAsString());
  EXPECT_NE(remote.out.find("peak_filter (M ch. 7)"), std::string::npos) << remote.out;
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace servotune::testing
