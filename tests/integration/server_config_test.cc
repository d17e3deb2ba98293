// servotuned's configuration file: defaults with no file, JSON values kept, bad values named.
#include <gtest/gtest.h>

#include "config.h"
#include "harness.h"

namespace servotune::server {
namespace {

TEST(ServerConfig, NoFileGivesTheDocumentedDefaults) {
  auto c = LoadServerConfig("");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(ApplyDefaultsAndValidate(&*c).ok());
  EXPECT_EQ(c->job_store(), "servotune-jobs.sqlite");
  EXPECT_EQ(c->workers(), 2u);
  EXPECT_EQ(c->limits().max_payload_bytes(), 64ull << 20);
  EXPECT_EQ(c->bus().status_period_ms(), 1000u);
  EXPECT_EQ(c->server_id().rfind("servotuned@", 0), 0u) << c->server_id();
  EXPECT_FALSE(c->plugin_dir().empty());
  EXPECT_EQ(PluginTimeout(*c, "anything"), std::chrono::minutes(10));
}

TEST(ServerConfig, ValuesFromTheFileWinAndPerPluginTimeoutsApply) {
  testing::TempDir dir;
  testing::WriteFile(dir.File("c.json"), R"({"server_id": "lab", "workers": 4,
      "limits": {"max_payload_bytes": 1000, "plugin_timeout_s": {"peak_filter": 2.5}},
      "bus": {"domain_id": 7}})");
  auto c = LoadServerConfig(dir.File("c.json"));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE(ApplyDefaultsAndValidate(&*c).ok());
  EXPECT_EQ(c->server_id(), "lab");
  EXPECT_EQ(c->workers(), 4u);
  EXPECT_EQ(c->limits().max_payload_bytes(), 1000u);
  EXPECT_EQ(c->bus().domain_id(), 7);
  EXPECT_EQ(PluginTimeout(*c, "peak_filter"), std::chrono::milliseconds(2500));
  EXPECT_EQ(PluginTimeout(*c, "ilc"), std::chrono::minutes(10));
}

TEST(ServerConfig, BadFilesAndValuesAreNamed) {
  testing::TempDir dir;
  EXPECT_EQ(LoadServerConfig(dir.File("missing.json")).status().field(), "--config");
  testing::WriteFile(dir.File("typo.json"), R"({"wrokers": 3})");
  const Status typo = LoadServerConfig(dir.File("typo.json")).status();
  EXPECT_EQ(typo.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(typo.message().find("wrokers"), std::string::npos) << typo.message();

  struct Case {
    const char* json;
    const char* field;
  };
  const Case cases[] = {
      {R"({"workers": 65})", "workers"},
      {R"({"bus": {"domain_id": 231}})", "bus.domain_id"},
      {R"({"bus": {"max_retained_results": 5000}})", "bus.max_retained_results"},
      {R"({"limits": {"default_timeout_s": -1}})", "limits.default_timeout_s"},
      {R"({"limits": {"plugin_timeout_s": {"ilc": -3}}})", "limits.plugin_timeout_s.ilc"},
      {R"({"log_level": "loud"})", "log_level"},
  };
  for (const Case& k : cases) {
    testing::WriteFile(dir.File("c.json"), k.json);
    auto c = LoadServerConfig(dir.File("c.json"));
    ASSERT_TRUE(c.ok()) << k.json;
    const Status st = ApplyDefaultsAndValidate(&*c);
    EXPECT_EQ(st.field(), k.field) << k.json << " -> " << st.ToString();
  }
}

}  // namespace
}  // namespace servotune::server
