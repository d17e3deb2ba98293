// The resonant_filter plugin through servotuned over DDS (the CLI's --server path): a thinned
// 2-case benchmark request gives the same design as the in-process run (the whole benchmark with
// SERVOTUNE_RF_FULL_REQUEST=1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "harness.h"
#include "servotune/sdk/json.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune {
namespace {

using namespace std::chrono_literals;
using testing::CliRun;
using testing::DomainLease;
using testing::ServerProcess;
using testing::TempDir;

std::string DataDir() {
  const char* env = std::getenv("SERVOTUNE_HDD_DATA");
  return env ? env : "/work/shared/data/hdd_benchmark";
}

TEST(ResonantFilterServer, DesignOverTheBusMatchesTheLocalDesign) {
  if (!std::filesystem::exists(DataDir() + "/frf_case1.csv")) GTEST_SKIP() << "no benchmark data";
  DomainLease domain;
  setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain.id()).c_str(), 1);
  unsetenv("CYCLONEDDS_URI");
  unsetenv("SERVOTUNE_DDS_CONFIG");
  TempDir dir;
  const std::string request = dir.File("request.json");
  // SERVOTUNE_RF_FULL_REQUEST=1: the whole benchmark (9 cases x 25 101 points, ~11 MB of
  // protobuf on the bus) instead of the thinned 2-case request.
  const bool full = std::getenv("SERVOTUNE_RF_FULL_REQUEST") != nullptr;
  const std::string selection = full ? "" : " --cases 4,9 --stride 10";
  const int made = std::system((testing::BinDir() + "/make_hdd_request --data " + DataDir() +
                                selection + " --omit-spectra --out " + request)
                                   .c_str());
  ASSERT_EQ(made, 0);
  ServerProcess server(dir);
  server.Start();
  CliRun remote = testing::RunCli(dir,
                                  {"design", "resonant_filter", "--request", request, "--server",
                                   "--wait", "--out", dir.File("remote.json"), "--timeout-s", "60"},
                                  90s);
  ASSERT_EQ(remote.exit_code, 0) << remote.err << "\n" << server.Log();
  CliRun local =
      testing::RunCli(dir, {"design", "resonant_filter", "--request", request, "--local", "--out",
                            dir.File("local.json"), "--plugin-dir", testing::PluginDir()});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  v1::ResonantFilterResult from_server, from_local;
  ASSERT_TRUE(ParseJson(testing::ReadFile(dir.File("remote.json")), &from_server).ok());
  ASSERT_TRUE(ParseJson(testing::ReadFile(dir.File("local.json")), &from_local).ok());
  EXPECT_TRUE(from_server.outcome().feasible());
  ASSERT_EQ(from_server.cases_size(), full ? 9 : 2);
  EXPECT_LT(from_server.worst_error_after_m(), from_server.worst_error_before_m());
  // The same deterministic computation in both places: identical filters and figures.
  ASSERT_EQ(from_server.filters_size(), from_local.filters_size());
  for (int a = 0; a < from_server.filters_size(); ++a) {
    for (int i = 0; i < from_server.filters(a).terms_size(); ++i) {
      EXPECT_EQ(from_server.filters(a).terms(i).rho1(), from_local.filters(a).terms(i).rho1());
      EXPECT_EQ(from_server.filters(a).terms(i).rho2(), from_local.filters(a).terms(i).rho2());
    }
  }
  EXPECT_EQ(from_server.worst_error_after_m(), from_local.worst_error_after_m());
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace servotune
