// servotuned and the servotune CLI as separate processes on a real Cyclone DDS domain (loopback, a
// domain of its own per test): round trips, idempotency, crash recovery, plugin crashes, bad input,
// large samples (issue 3, "Tests with real processes").
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <regex>
#include <thread>

#include "harness.h"
#include "servotune/bus/design_client.h"
#include "servotune/v1/analysis.pb.h"
#include "servotune/v1/test_plugins.pb.h"
#include "sqlite_job_store.h"

namespace servotune::testing {
namespace {

using namespace std::chrono_literals;
using bus::DesignState;

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v =
        (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint8_t(bytes[i]) << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string RandomBytes(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

std::string SleepJson(int duration_ms, int progress_interval_ms = 100) {
  return "{\"duration_ms\": " + std::to_string(duration_ms) +
         ", \"progress_interval_ms\": " + std::to_string(progress_interval_ms) + "}";
}

int CountOccurrences(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

class BusIntegration : public ::testing::Test {
 protected:
  void SetUp() override {
    setenv("SERVOTUNE_DDS_DOMAIN", std::to_string(domain_.id()).c_str(), 1);
    unsetenv("CYCLONEDDS_URI");  // the bundled loopback configuration
    unsetenv("SERVOTUNE_DDS_CONFIG");
  }

  void TearDown() override {
    if (HasFailure() && server_) {
      std::cerr << "---- servotuned log ----\n" << server_->Log() << "------------------------\n";
    }
    client_.reset();
  }

  // Starts servotuned and waits until this test's client sees it.
  ServerProcess& StartServer(std::vector<std::string> extra_args = {}) {
    server_ = std::make_unique<ServerProcess>(dir_, std::move(extra_args));
    server_->Start();
    WaitForServer();
    return *server_;
  }

  void WaitForServer() {
    auto seen = Client().WaitForServer(30s, "test_noop");
    ASSERT_TRUE(seen.ok()) << seen.status().ToString() << "\n" << server_->Log();
  }

  bus::DesignClient& Client() {
    if (!client_) {
      auto c = bus::DesignClient::Open(bus::BusOptions{}, "integration-test");
      EXPECT_TRUE(c.ok()) << c.status().ToString();
      client_ = std::move(*c);
    }
    return *client_;
  }

  bus::DesignRequest Request(const std::string& id, const std::string& plugin,
                             const std::string& payload_type, std::string payload) {
    bus::DesignRequest r;
    r.request_id = id;
    r.client_id = "integration-test";
    r.plugin = plugin;
    r.payload_type = payload_type;
    r.payload = std::move(payload);
    return r;
  }

  bus::RequestProgress SendAndWait(const bus::DesignRequest& r,
                                   std::chrono::milliseconds timeout = 60s) {
    EXPECT_TRUE(Client().Submit(r).ok());
    auto done = Client().Wait(r.request_id, timeout);
    EXPECT_TRUE(done.ok()) << r.request_id << ": " << done.status().ToString();
    return done.ok() ? *done : bus::RequestProgress{};
  }

  std::string Path(const std::string& name) const { return dir_.File(name); }

  DomainLease domain_;
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<bus::DesignClient> client_;
};

// ---- round trip -------------------------------------------------------------------------------

TEST_F(BusIntegration, RoundTripResultIsIdenticalToLocal) {
  const std::string plugin = "analysis";
  const std::string request =
      std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/analysis_request.json";
  StartServer();
  CliRun remote = RunCli(dir_, {"design", plugin, "--request", request, "--server", "--wait",
                                "--out", Path("remote.json"), "--timeout-s", "60"});
  ASSERT_EQ(remote.exit_code, 0) << remote.err;
  CliRun local = RunCli(dir_, {"design", plugin, "--request", request, "--local", "--out",
                               Path("local.json"), "--plugin-dir", PluginDir()});
  ASSERT_EQ(local.exit_code, 0) << local.err;
  const std::string remote_json = ReadFile(Path("remote.json"));
  EXPECT_GT(remote_json.size(), 10u);
  EXPECT_EQ(remote_json, ReadFile(Path("local.json"))) << "plugin " << plugin;
}

// ---- idempotency ------------------------------------------------------------------------------

TEST_F(BusIntegration, DuplicateRequestIdRunsOnceAndBothCallersGetTheResult) {
  StartServer();
  WriteFile(Path("sleep.json"), SleepJson(1500));
  const std::string id = "dup-" + std::to_string(domain_.id());
  const std::vector<std::string> args = {
      "design", "test_sleep", "--request", Path("sleep.json"), "--server",
      "--wait", "--id",       id,          "--timeout-s",      "60"};
  auto first_args = args, second_args = args;
  first_args.insert(first_args.end(), {"--out", Path("first.json")});
  second_args.insert(second_args.end(), {"--out", Path("second.json")});
  auto first = StartCli(dir_, "first", first_args);
  std::this_thread::sleep_for(300ms);  // the second arrives while the first runs
  auto second = StartCli(dir_, "second", second_args);
  ASSERT_EQ(first->Wait(60s), 0) << ReadFile(Path("first.err"));
  ASSERT_EQ(second->Wait(60s), 0) << ReadFile(Path("second.err"));
  const std::string result = ReadFile(Path("first.json"));
  EXPECT_NE(result.find("slept_ms"), std::string::npos) << result;
  EXPECT_EQ(result, ReadFile(Path("second.json")));

  // A third caller after the end gets the stored answer; nothing runs again.
  auto third_args = args;
  third_args.insert(third_args.end(), {"--out", Path("third.json")});
  CliRun third = RunCli(dir_, third_args);
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_EQ(result, ReadFile(Path("third.json")));

  const std::string log = server_->Log();
  EXPECT_EQ(CountOccurrences(log, "\"event\":\"running\",\"request_id\":\"" + id + "\""), 1) << log;
  ASSERT_EQ(server_->Stop(), 0);
  auto store = server::OpenSqliteJobStore(server_->job_store());
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  auto record = (*store)->Get(id);
  ASSERT_TRUE(record.ok() && record->has_value());
  EXPECT_EQ((*record)->attempts, 1);
  EXPECT_EQ((*record)->state, server::DesignState::kDone);
}

// ---- crash recovery ---------------------------------------------------------------------------

TEST_F(BusIntegration, KillNineWhileRunningResumesAndPublishesEachResultOnce) {
  StartServer({"--workers", "2"});
  const std::string tag = std::to_string(domain_.id());
  const std::string a = "kill-a-" + tag, b = "kill-b-" + tag, c = "kill-c-" + tag;
  for (const auto& id : {a, b, c}) Client().Track(id);
  // a: a CLI process that waits through the crash; b, c: this test's client; c stays queued.
  WriteFile(Path("sleep.json"), SleepJson(2500));
  auto waiter = StartCli(dir_, "waiter",
                         {"design", "test_sleep", "--request", Path("sleep.json"), "--server",
                          "--wait", "--id", a, "--out", Path("a.json"), "--timeout-s", "90"});
  v1::TestSleepRequest sleep;
  sleep.set_duration_ms(2500);
  sleep.set_progress_interval_ms(100);
  std::this_thread::sleep_for(200ms);
  for (const auto& id : {b, c}) {
    ASSERT_TRUE(Client()
                    .Submit(Request(id, "test_sleep", "servotune.v1.TestSleepRequest",
                                    sleep.SerializeAsString()))
                    .ok());
    std::this_thread::sleep_for(50ms);  // b before c
  }
  // Kill when two are running and the third waits.
  const auto until = std::chrono::steady_clock::now() + 20s;
  int running = 0;
  while (std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE(Client().Poll(50ms).ok());
    running = 0;
    for (const auto& id : {a, b, c}) {
      const bus::RequestProgress* p = Client().Find(id);
      if (p && p->status && p->status->state == DesignState::kRunning && p->status->progress > 0) {
        ++running;
      }
    }
    if (running == 2) break;
  }
  ASSERT_EQ(running, 2) << server_->Log();
  server_->Kill9();
  {
    auto store = server::OpenSqliteJobStore(server_->job_store());
    ASSERT_TRUE(store.ok());
    auto unfinished = (*store)->Unfinished();
    ASSERT_TRUE(unfinished.ok());
    EXPECT_EQ(unfinished->size(), 3u) << "all three accepted, none finished at the kill";
  }

  server_->Start();  // same job store
  for (const auto& id : {a, b, c}) {
    auto done = Client().Wait(id, 60s);
    ASSERT_TRUE(done.ok()) << id << ": " << done.status().ToString() << "\n" << server_->Log();
    EXPECT_EQ(done->status->state, DesignState::kDone) << done->status->message;
  }
  ASSERT_EQ(waiter->Wait(60s), 0) << ReadFile(Path("waiter.err"));
  v1::TestSleepResult slept;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadFile(Path("a.json")), &slept).ok());
  EXPECT_GE(slept.slept_ms(), 2500u);

  // Nothing more arrives: each result was published exactly once.
  const auto settle = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < settle) ASSERT_TRUE(Client().Poll(100ms).ok());
  for (const auto& id : {a, b, c}) EXPECT_EQ(Client().Find(id)->results_received, 1) << id;

  ASSERT_EQ(server_->Stop(), 0);
  auto store = server::OpenSqliteJobStore(server_->job_store());
  ASSERT_TRUE(store.ok());
  for (const auto& [id, attempts] : {std::pair{a, 2}, {b, 2}, {c, 1}}) {
    auto r = (*store)->Get(id);
    ASSERT_TRUE(r.ok() && r->has_value()) << id;
    EXPECT_EQ((*r)->state, server::DesignState::kDone) << id;
    EXPECT_TRUE((*r)->published) << id;
    EXPECT_EQ((*r)->attempts, attempts) << id << ": interrupted runs start again, queued ones once";
  }
  auto unpublished = (*store)->Unpublished();
  ASSERT_TRUE(unpublished.ok());
  EXPECT_TRUE(unpublished->empty());
}

// ---- plugin crash -----------------------------------------------------------------------------

TEST_F(BusIntegration, CrashingPluginFailsClearlyAndTheNextRequestSucceeds) {
  StartServer();
  WriteFile(Path("crash.json"), "{\"how\": \"SEGFAULT\"}");
  CliRun crash = RunCli(dir_, {"design", "test_crash", "--request", Path("crash.json"), "--server",
                               "--wait", "--timeout-s", "60"});
  EXPECT_EQ(crash.exit_code, 3) << crash.err;
  EXPECT_NE(crash.err.find("crashed"), std::string::npos) << crash.err;
  EXPECT_NE(crash.err.find("SIGSEGV"), std::string::npos) << crash.err;

  WriteFile(Path("noop.json"), "{\"data\": \"aGVsbG8=\"}");
  CliRun next = RunCli(dir_, {"design", "test_noop", "--request", Path("noop.json"), "--server",
                              "--wait", "--timeout-s", "60"});
  EXPECT_EQ(next.exit_code, 0) << next.err;
  EXPECT_NE(next.out.find("aGVsbG8="), std::string::npos) << next.out;
  EXPECT_TRUE(server_->Running());
}

// ---- bad input --------------------------------------------------------------------------------

TEST_F(BusIntegration, BadInputIsRejectedOrFailedNamingTheCauseAndTheServerStaysUp) {
  WriteFile(Path("config.json"), "{\"limits\": {\"max_payload_bytes\": 1048576}}");
  StartServer({"--config", Path("config.json")});
  const std::string noop_type = "servotune.v1.TestNoopPayload";
  v1::TestNoopPayload small;
  small.set_data("x");

  struct Row {
    std::string name;
    bus::DesignRequest request;
    DesignState state;
    StatusCode code;
    std::string field;     // the field the status names
    std::string mentions;  // a word its message has
  };
  std::vector<Row> rows;
  rows.push_back(
      {"garbage payload bytes",
       Request("bad-garbage", "test_noop", noop_type, std::string("\xff\xff\xff\xff\xff", 5)),
       DesignState::kFailed, StatusCode::kInvalidArgument, "payload", "not a valid"});
  rows.push_back({"unknown plugin",
                  Request("bad-plugin", "no_such_plugin", noop_type, small.SerializeAsString()),
                  DesignState::kRejected, StatusCode::kNotFound, "plugin", "no_such_plugin"});
  rows.push_back(
      {"wrong payload_type",
       Request("bad-type", "test_noop", "servotune.v1.TestSleepRequest", small.SerializeAsString()),
       DesignState::kRejected, StatusCode::kInvalidArgument, "payload_type",
       "servotune.v1.TestNoopPayload"});
  v1::TestNoopPayload big;
  big.set_data(RandomBytes(1536 * 1024, 2));
  rows.push_back({"oversized payload",
                  Request("bad-size", "test_noop", noop_type, big.SerializeAsString()),
                  DesignState::kRejected, StatusCode::kInvalidArgument, "payload", "1048576"});
  {
    bus::DesignRequest r = Request("bad-api", "test_noop", noop_type, small.SerializeAsString());
    r.api_version = 99;
    rows.push_back({"api_version", r, DesignState::kRejected, StatusCode::kInvalidArgument,
                    "api_version", "99"});
  }

  const std::string example =
      std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/analysis_request.json";
  {
    v1::AnalysisRequest base;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadFile(example), &base).ok());
    ASSERT_GT(base.plant().re_size(), 5);
    v1::AnalysisRequest nan = base;
    nan.mutable_plant()->set_re(5, std::nan(""));
    rows.push_back(
        {"NaN in data",
         Request("bad-nan", "analysis", "servotune.v1.AnalysisRequest", nan.SerializeAsString()),
         DesignState::kFailed, StatusCode::kInvalidArgument, "plant", "NaN"});
    v1::AnalysisRequest sizes = base;
    sizes.mutable_plant()->mutable_im()->RemoveLast();
    rows.push_back({"mismatched sizes",
                    Request("bad-sizes", "analysis", "servotune.v1.AnalysisRequest",
                            sizes.SerializeAsString()),
                    DesignState::kFailed, StatusCode::kInvalidArgument, "plant", ""});
  }

  for (const Row& row : rows) {
    SCOPED_TRACE(row.name);
    bus::RequestProgress p = SendAndWait(row.request);
    ASSERT_TRUE(p.status.has_value());
    EXPECT_EQ(p.status->state, row.state)
        << bus::DesignStateName(p.status->state) << ": " << p.status->message;
    EXPECT_EQ(p.status->code, static_cast<int32_t>(row.code)) << p.status->message;
    EXPECT_NE(p.status->field.find(row.field), std::string::npos)
        << "field '" << p.status->field << "', message: " << p.status->message;
    EXPECT_NE(p.status->message.find(row.mentions), std::string::npos) << p.status->message;
    EXPECT_FALSE(p.result.has_value());
  }

  // Still serving: a good request after the table.
  bus::RequestProgress good =
      SendAndWait(Request("good-after-bad", "test_noop", noop_type, small.SerializeAsString()));
  ASSERT_TRUE(good.status.has_value());
  EXPECT_EQ(good.status->state, DesignState::kDone) << good.status->message;
  ASSERT_TRUE(good.result.has_value());
  EXPECT_EQ(good.result->payload, small.SerializeAsString());
  EXPECT_TRUE(server_->Running());
}

// ---- large samples ----------------------------------------------------------------------------

TEST_F(BusIntegration, SevenMegabyteRequestGoesThrough) {
  StartServer();
  const std::string data = RandomBytes(7 * 1024 * 1024, 3);
  const std::string encoded = Base64(data);
  WriteFile(Path("big.json"), "{\"data\": \"" + encoded + "\"}");
  CliRun run = RunCli(dir_,
                      {"design", "test_noop", "--request", Path("big.json"), "--server", "--wait",
                       "--out", Path("big-result.json"), "--timeout-s", "120"},
                      180s);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  v1::TestNoopPayload echoed;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(ReadFile(Path("big-result.json")), &echoed).ok());
  EXPECT_EQ(echoed.data().size(), data.size());
  EXPECT_TRUE(echoed.data() == data);
}

// ---- the CLI's other commands -----------------------------------------------------------------

TEST_F(BusIntegration, NoServerExitsWithCode4) {
  CliRun status = RunCli(dir_, {"status", "--timeout-s", "1"}, 20s);
  EXPECT_EQ(status.exit_code, 4) << status.err;
  EXPECT_NE(status.err.find("no servotuned found"), std::string::npos) << status.err;
  WriteFile(Path("noop.json"), "{}");
  CliRun design = RunCli(dir_,
                         {"design", "test_noop", "--request", Path("noop.json"), "--server",
                          "--wait", "--timeout-s", "1"},
                         20s);
  EXPECT_EQ(design.exit_code, 4) << design.err;
}

TEST_F(BusIntegration, StatusWatchCancelAndResultCommands) {
  StartServer();
  CliRun status = RunCli(dir_, {"status"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("it-server"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("test_noop 0.1.0  servotune.v1.TestNoopPayload"), std::string::npos)
      << status.out;

  // A quiet plugin (one progress report in 3 s): the server's heartbeat still says `running` every
  // second; `watch` (not on a terminal) prints one line per status.
  WriteFile(Path("quiet.json"), SleepJson(3000, 5000));
  const std::string quiet = "quiet-" + std::to_string(domain_.id());
  CliRun submitted = RunCli(
      dir_, {"design", "test_sleep", "--request", Path("quiet.json"), "--server", "--id", quiet});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  // The first state the client sees: accepted, or already running (keep-last 1 per request).
  EXPECT_TRUE(submitted.out.find(quiet + " accepted") != std::string::npos ||
              submitted.out.find(quiet + " running") != std::string::npos)
      << submitted.out;
  CliRun watched = RunCli(dir_, {"watch", quiet, "--timeout-s", "30"});
  EXPECT_EQ(watched.exit_code, 0) << watched.err;
  EXPECT_GE(CountOccurrences(watched.out, " running"), 2) << watched.out;
  EXPECT_NE(watched.out.find(quiet + " done"), std::string::npos) << watched.out;
  CliRun result = RunCli(dir_, {"result", quiet, "--out", Path("quiet-result.json")});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(ReadFile(Path("quiet-result.json")).find("slept_ms"), std::string::npos);

  // Cancel a running request within a progress interval.
  WriteFile(Path("long.json"), SleepJson(30000, 100));
  const std::string id = "cancel-" + std::to_string(domain_.id());
  ASSERT_EQ(
      RunCli(dir_, {"design", "test_sleep", "--request", Path("long.json"), "--server", "--id", id})
          .exit_code,
      0);
  auto watcher = StartCli(dir_, "watcher", {"watch", id, "--timeout-s", "60"});
  std::this_thread::sleep_for(1s);
  const auto cancel_start = std::chrono::steady_clock::now();
  CliRun cancel = RunCli(dir_, {"cancel", id, "--reason", "test"});
  const auto cancel_took = std::chrono::steady_clock::now() - cancel_start;
  EXPECT_EQ(cancel.exit_code, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("cancelled"), std::string::npos) << cancel.out;
  EXPECT_LT(cancel_took, 10s);
  EXPECT_EQ(watcher->Wait(30s), 3) << ReadFile(Path("watcher.err"));
  const std::string watch_out = ReadFile(Path("watcher.out"));
  EXPECT_NE(watch_out.find(id + " running progress="), std::string::npos) << watch_out;
  CliRun cancelled = RunCli(dir_, {"result", id});
  EXPECT_EQ(cancelled.exit_code, 3) << cancelled.err;
  EXPECT_NE(cancelled.err.find("cancelled by"), std::string::npos) << cancelled.err;

  CliRun unknown = RunCli(dir_, {"result", "no-such-request"});
  EXPECT_EQ(unknown.exit_code, 2) << unknown.err;
  CliRun cancel_unknown = RunCli(dir_, {"cancel", "no-such-request"});
  EXPECT_EQ(cancel_unknown.exit_code, 2) << cancel_unknown.err;
  EXPECT_TRUE(server_->Running());
}

}  // namespace
}  // namespace servotune::testing
