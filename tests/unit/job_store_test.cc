// The job store (DESIGN.md §6): acceptance is idempotent, and whatever was acknowledged survives a
// crash of the process, including kill -9 in the middle of a write.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "sqlite_job_store.h"

namespace servotune::server {
namespace {

namespace fs = std::filesystem;

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("job_store_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "jobs.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<JobStore> OpenStore(const SqliteJobStoreOptions& options = {}) {
    auto store = OpenSqliteJobStore(path_, options);
    EXPECT_TRUE(store.ok()) << store.status().ToString();
    return store.ok() ? std::move(store).value() : nullptr;
  }

  fs::path dir_;
  std::string path_;
};

JobRecord Request(const std::string& id, std::string payload = "payload") {
  JobRecord r;
  r.request_id = id;
  r.client_id = "client-7";
  r.plugin = "analyze";
  r.payload_type = "servotune.v1.AnalyzeRequest";
  r.payload = std::move(payload);
  r.deadline_unix_ms = 1'700'000'123'456;
  r.priority = 3;
  r.machine_id = "hdd-12";
  return r;
}

// "k17" (built by appending: GCC 12 warns falsely on "k" + std::string under -O2, bug 105329).
std::string KillTestId(int i) {
  std::string id = "k";
  id += std::to_string(i);
  return id;
}

std::string RandomBytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (auto& c : s) c = static_cast<char>(rng());
  return s;
}

// The single integer a query returns, read with a connection of the test's own (-1 on error).
int64_t Count(sqlite3* db, const char* sql) {
  sqlite3_stmt* stmt = nullptr;
  int64_t n = -1;
  if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    n = sqlite3_column_int64(stmt, 0);
  }
  sqlite3_finalize(stmt);
  return n;
}

int64_t TableCount(sqlite3* db, const std::string& table) {
  return Count(
      db, ("SELECT COUNT(*) FROM sqlite_schema WHERE type = 'table' AND name = '" + table + "'")
              .c_str());
}

TEST_F(JobStoreTest, AcceptThenGetReturnsTheRequestAsAccepted) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  // Protobuf bytes contain NULs; they must survive as a blob.
  const std::string payload("\x0a\x00\x01\xff\x00", 5);
  auto accepted = store->Accept(Request("r1", payload));
  ASSERT_TRUE(accepted.ok()) << accepted.status().ToString();
  EXPECT_TRUE(accepted->is_new);
  EXPECT_EQ(accepted->record.state, DesignState::kAccepted);
  EXPECT_GT(accepted->record.accepted_unix_ms, 0);

  auto got = store->Get("r1");
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  ASSERT_TRUE(got->has_value());
  const JobRecord& r = **got;
  EXPECT_EQ(r.request_id, "r1");
  EXPECT_EQ(r.client_id, "client-7");
  EXPECT_EQ(r.plugin, "analyze");
  EXPECT_EQ(r.payload_type, "servotune.v1.AnalyzeRequest");
  EXPECT_EQ(r.payload, payload);
  EXPECT_EQ(r.deadline_unix_ms, 1'700'000'123'456);
  EXPECT_EQ(r.priority, 3);
  EXPECT_EQ(r.machine_id, "hdd-12");
  EXPECT_EQ(r.state, DesignState::kAccepted);
  EXPECT_EQ(r.attempts, 0);
  EXPECT_FALSE(r.published);
  EXPECT_EQ(r.result, "");

  auto missing = store->Get("nope");
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());
}

TEST_F(JobStoreTest, DuplicateAcceptReturnsTheFirstRecord) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Accept(Request("dup", "first")).ok());
  ASSERT_TRUE(store->MarkRunning("dup").ok());

  JobRecord second = Request("dup", "second");
  second.client_id = "another-client";
  auto again = store->Accept(second);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(again->is_new);
  EXPECT_EQ(again->record.payload, "first");
  EXPECT_EQ(again->record.client_id, "client-7");
  EXPECT_EQ(again->record.state, DesignState::kRunning);
  EXPECT_EQ(again->record.attempts, 1);
}

TEST_F(JobStoreTest, ConcurrentAcceptsOfOneIdInsertItOnce) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  constexpr int kThreads = 4;
  constexpr int kIds = 50;
  std::atomic<int> new_count{0};
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kIds; ++i) {
        auto out =
            store->Accept(Request("id-" + std::to_string(i), "from thread " + std::to_string(t)));
        if (!out.ok()) {
          ++errors;
        } else if (out->is_new) {
          ++new_count;
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(new_count.load(), kIds);
  auto unfinished = store->Unfinished();
  ASSERT_TRUE(unfinished.ok());
  EXPECT_EQ(unfinished->size(), static_cast<size_t>(kIds));
}

TEST_F(JobStoreTest, UnfinishedAfterASimulatedCrashListsAcceptedAndRunningOldestFirst) {
  {
    auto store = OpenStore();
    ASSERT_NE(store, nullptr);
    for (const char* id : {"a", "b", "c", "d"}) ASSERT_TRUE(store->Accept(Request(id)).ok());
    ASSERT_TRUE(store->MarkRunning("b").ok());
    ASSERT_TRUE(store->MarkRunning("c").ok());
    ASSERT_TRUE(store->Finish("c", JobOutcome::Done("servotune.v1.R", "res")).ok());
    // The store is closed here without finishing a, b or d: what a crash leaves behind.
  }
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  auto unfinished = store->Unfinished();
  ASSERT_TRUE(unfinished.ok()) << unfinished.status().ToString();
  ASSERT_EQ(unfinished->size(), 3u);
  EXPECT_EQ((*unfinished)[0].request_id, "a");
  EXPECT_EQ((*unfinished)[0].state, DesignState::kAccepted);
  EXPECT_EQ((*unfinished)[1].request_id, "b");
  EXPECT_EQ((*unfinished)[1].state, DesignState::kRunning);
  EXPECT_EQ((*unfinished)[1].attempts, 1);
  EXPECT_EQ((*unfinished)[2].request_id, "d");
  EXPECT_EQ((*unfinished)[0].payload, "payload");

  // Resuming b counts a second attempt.
  ASSERT_TRUE(store->MarkRunning("b").ok());
  EXPECT_EQ((*store->Get("b"))->attempts, 2);
}

TEST_F(JobStoreTest, FinishThenUnpublishedThenMarkPublished) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  for (const char* id : {"ok", "bad", "stop", "pending"}) {
    ASSERT_TRUE(store->Accept(Request(id)).ok());
  }
  ASSERT_TRUE(store->MarkRunning("ok").ok());
  ASSERT_TRUE(store->Finish("ok", JobOutcome::Done("servotune.v1.AnalyzeResult", "RESULT")).ok());
  ASSERT_TRUE(
      store
          ->Finish("bad", JobOutcome::Ended(DesignState::kFailed,
                                            StatusAt(StatusCode::kInvalidArgument,
                                                     "plant.freq_hz[3]", "plant.freq_hz[3]: NaN")))
          .ok());
  ASSERT_TRUE(store
                  ->Finish("stop", JobOutcome::Ended(
                                       DesignState::kCancelled,
                                       Status(StatusCode::kCancelled, "cancelled by request")))
                  .ok());

  auto ok = store->Get("ok");
  ASSERT_TRUE(ok.ok() && ok->has_value());
  EXPECT_EQ((*ok)->state, DesignState::kDone);
  EXPECT_EQ((*ok)->result_type, "servotune.v1.AnalyzeResult");
  EXPECT_EQ((*ok)->result, "RESULT");
  EXPECT_GE((*ok)->finished_unix_ms, (*ok)->accepted_unix_ms);
  auto bad = store->Get("bad");
  EXPECT_EQ((*bad)->state, DesignState::kFailed);
  EXPECT_EQ((*bad)->error_code, 1);
  EXPECT_EQ((*bad)->message, "plant.freq_hz[3]: NaN");
  EXPECT_EQ((*bad)->field, "plant.freq_hz[3]");

  auto unpublished = store->Unpublished();
  ASSERT_TRUE(unpublished.ok());
  std::set<std::string> ids;
  for (const auto& r : *unpublished) ids.insert(r.request_id);
  EXPECT_EQ(ids, (std::set<std::string>{"ok", "bad", "stop"}));

  ASSERT_TRUE(store->MarkPublished("ok").ok());
  ASSERT_TRUE(store->MarkPublished("stop").ok());
  unpublished = store->Unpublished();
  ASSERT_TRUE(unpublished.ok());
  ASSERT_EQ(unpublished->size(), 1u);
  EXPECT_EQ((*unpublished)[0].request_id, "bad");
  EXPECT_TRUE((*store->Get("ok"))->published);

  // Only "pending" is left to resume.
  auto unfinished = store->Unfinished();
  ASSERT_EQ(unfinished->size(), 1u);
  EXPECT_EQ((*unfinished)[0].request_id, "pending");

  auto counts = store->CountByState();
  ASSERT_TRUE(counts.ok());
  std::map<DesignState, int64_t> by_state(counts->begin(), counts->end());
  EXPECT_EQ(by_state[DesignState::kDone], 1);
  EXPECT_EQ(by_state[DesignState::kFailed], 1);
  EXPECT_EQ(by_state[DesignState::kCancelled], 1);
  EXPECT_EQ(by_state[DesignState::kAccepted], 1);
  EXPECT_EQ(by_state.count(DesignState::kRunning), 0u);
}

TEST_F(JobStoreTest, AFinishedRequestIsNotFinishedOrStartedAgain) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Accept(Request("once")).ok());
  ASSERT_TRUE(store->Finish("once", JobOutcome::Done("T", "first result")).ok());

  Status again = store->Finish("once", JobOutcome::Done("T", "second result"));
  EXPECT_EQ(again.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(again.message().find("already done"), std::string::npos) << again.message();
  EXPECT_EQ((*store->Get("once"))->result, "first result");
  EXPECT_EQ(store->MarkRunning("once").code(), StatusCode::kInvalidArgument);

  EXPECT_EQ(store->MarkRunning("ghost").code(), StatusCode::kNotFound);
  EXPECT_EQ(store->MarkPublished("ghost").code(), StatusCode::kNotFound);
  EXPECT_EQ(store->Finish("ghost", JobOutcome::Done("", "")).code(), StatusCode::kNotFound);
  EXPECT_EQ(store->Finish("once", JobOutcome::Ended(DesignState::kRunning, Status::Ok())).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(store->Accept(Request("")).status().code(), StatusCode::kInvalidArgument);
}

TEST_F(JobStoreTest, PurgeDeletesOnlyPublishedFinishedJobsOlderThanTheCutoff) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  for (const char* id : {"old-published", "old-unpublished", "running"}) {
    ASSERT_TRUE(store->Accept(Request(id)).ok());
  }
  ASSERT_TRUE(store->Finish("old-published", JobOutcome::Done("T", "r")).ok());
  ASSERT_TRUE(store->MarkPublished("old-published").ok());
  ASSERT_TRUE(store->Finish("old-unpublished", JobOutcome::Done("T", "r")).ok());
  ASSERT_TRUE(store->MarkRunning("running").ok());

  const int64_t future = (*store->Get("old-published"))->finished_unix_ms + 1;
  ASSERT_TRUE(store->PurgeFinishedBefore(future - 1).ok());  // nothing is older than itself
  EXPECT_TRUE((*store->Get("old-published")).has_value());
  ASSERT_TRUE(store->PurgeFinishedBefore(future).ok());
  EXPECT_FALSE((*store->Get("old-published")).has_value());
  EXPECT_TRUE((*store->Get("old-unpublished")).has_value());
  EXPECT_TRUE((*store->Get("running")).has_value());
}

TEST_F(JobStoreTest, TenMegabyteBlobsRoundTrip) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  const std::string payload = RandomBytes(10u << 20, 1);
  const std::string result = RandomBytes(10u << 20, 2);
  ASSERT_TRUE(store->Accept(Request("big", payload)).ok());
  ASSERT_TRUE(store->Finish("big", JobOutcome::Done("T", result)).ok());
  store.reset();

  store = OpenStore();
  auto got = store->Get("big");
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_TRUE((*got)->payload == payload);
  EXPECT_TRUE((*got)->result == result);
}

TEST_F(JobStoreTest, SynchronousFullStoresAndReads) {
  SqliteJobStoreOptions options;
  options.synchronous_full = true;
  auto store = OpenStore(options);
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Accept(Request("f")).ok());
  EXPECT_TRUE((*store->Get("f")).has_value());
}

TEST_F(JobStoreTest, GarbageFileIsRefusedWithAStatusNamingThePath) {
  {
    std::ofstream garbage(path_, std::ios::binary);
    garbage << RandomBytes(8192, 3);
  }
  auto store = OpenSqliteJobStore(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store.status().field(), "job_store");
  EXPECT_NE(store.status().message().find(path_), std::string::npos) << store.status().message();
  EXPECT_NE(store.status().message().find("not a database"), std::string::npos)
      << store.status().message();
}

TEST_F(JobStoreTest, MissingDirectoryIsRefusedWithAStatus) {
  const std::string path = (dir_ / "no" / "such" / "dir" / "jobs.sqlite").string();
  auto store = OpenSqliteJobStore(path);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().field(), "job_store");
  EXPECT_NE(store.status().message().find(path), std::string::npos) << store.status().message();
}

TEST_F(JobStoreTest, NewerSchemaVersionIsRefused) {
  { ASSERT_NE(OpenStore(), nullptr); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "UPDATE schema_version SET version = 99", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  auto store = OpenSqliteJobStore(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("schema version 99"), std::string::npos)
      << store.status().message();
}

// A version 1 store (payload and result inside the jobs rows), made here with that version's
// schema, is refused with the file, its version and the version this server reads; it is left as
// it was.
TEST_F(JobStoreTest, VersionOneStoreIsRefusedNamingTheFileAndBothVersions) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "PRAGMA journal_mode=WAL;"
                         "CREATE TABLE schema_version (version INTEGER NOT NULL);"
                         "INSERT INTO schema_version VALUES (1);"
                         "CREATE TABLE jobs (request_id TEXT NOT NULL UNIQUE, client_id TEXT, "
                         "plugin TEXT, payload_type TEXT, payload BLOB, deadline_unix_ms INTEGER, "
                         "priority INTEGER, machine_id TEXT, state TEXT, error_code INTEGER, "
                         "message TEXT, field TEXT, result_type TEXT, result BLOB, "
                         "published INTEGER, attempts INTEGER, accepted_unix_ms INTEGER, "
                         "finished_unix_ms INTEGER);"
                         "INSERT INTO jobs VALUES ('old', 'c', 'p', 't', x'01', 0, 0, 'm', "
                         "'accepted', 0, '', '', '', x'', 0, 0, 1, 0);",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);

  auto store = OpenSqliteJobStore(path_);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(store.status().field(), "job_store");
  const std::string& message = store.status().message();
  EXPECT_NE(message.find(path_), std::string::npos) << message;
  EXPECT_NE(message.find("schema version 1;"), std::string::npos) << message;
  EXPECT_NE(message.find("reads version 2"), std::string::npos) << message;

  // Nothing was added to the old file.
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(TableCount(db, "payloads"), 0);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM jobs"), 1);
  sqlite3_close(db);
}

// State changes touch only the jobs row: after each one the 10 MB payload (and, once finished, the
// 10 MB result) reads back byte for byte, also from a reopened store.
TEST_F(JobStoreTest, StateChangesAfterATenMegabyteAcceptKeepTheBlobs) {
  const std::string payload = RandomBytes(10u << 20, 4);
  const std::string result = RandomBytes(10u << 20, 5);
  {
    auto store = OpenStore();
    ASSERT_NE(store, nullptr);
    auto accepted = store->Accept(Request("big", payload));
    ASSERT_TRUE(accepted.ok()) << accepted.status().ToString();
    EXPECT_TRUE(accepted->record.payload == payload);
    ASSERT_TRUE(store->MarkRunning("big").ok());
    auto running = store->Get("big");
    ASSERT_TRUE(running.ok() && running->has_value());
    EXPECT_EQ((*running)->state, DesignState::kRunning);
    EXPECT_TRUE((*running)->payload == payload);
    EXPECT_EQ((*running)->result, "");

    ASSERT_TRUE(store->Finish("big", JobOutcome::Done("T", result)).ok());
    // A refused second Finish keeps the first result.
    EXPECT_FALSE(store->Finish("big", JobOutcome::Done("T", "other")).ok());
    ASSERT_TRUE(store->MarkPublished("big").ok());
  }
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  auto got = store->Get("big");
  ASSERT_TRUE(got.ok() && got->has_value());
  EXPECT_EQ((*got)->state, DesignState::kDone);
  EXPECT_TRUE((*got)->published);
  EXPECT_EQ((*got)->attempts, 1);
  EXPECT_TRUE((*got)->payload == payload);
  EXPECT_TRUE((*got)->result == result);
}

// New stores get 16 KiB pages (tests/bench/job_store_bench: multi-megabyte blobs are ~4x faster
// than with 4 KiB pages); a file that already has pages keeps its page size and still works.
TEST_F(JobStoreTest, NewStoresUseSixteenKibPagesAndExistingFilesKeepTheirs) {
  { ASSERT_NE(OpenStore(), nullptr); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(Count(db, "PRAGMA page_size"), 16384);
  sqlite3_close(db);

  const std::string other = (dir_ / "small_pages.sqlite").string();
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA page_size=4096; CREATE TABLE unrelated (x INTEGER)", nullptr,
                         nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  {
    auto store = OpenSqliteJobStore(other);
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    const std::string payload = RandomBytes(100000, 8);
    ASSERT_TRUE((*store)->Accept(Request("p", payload)).ok());
    EXPECT_TRUE((*(*store)->Get("p"))->payload == payload);
  }
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(Count(db, "PRAGMA page_size"), 4096);
  sqlite3_close(db);
}

// Purging a job deletes its payload and result rows with it; the blobs of jobs that are kept stay.
TEST_F(JobStoreTest, PurgeDeletesTheBlobsOfPurgedJobs) {
  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  for (const char* id : {"gone", "kept-unpublished", "kept-running"}) {
    ASSERT_TRUE(store->Accept(Request(id, RandomBytes(1u << 20, 6))).ok());
  }
  ASSERT_TRUE(store->Finish("gone", JobOutcome::Done("T", RandomBytes(1u << 20, 7))).ok());
  ASSERT_TRUE(store->MarkPublished("gone").ok());
  ASSERT_TRUE(store->Finish("kept-unpublished", JobOutcome::Done("T", "r")).ok());
  ASSERT_TRUE(store->MarkRunning("kept-running").ok());
  const int64_t cutoff = (*store->Get("gone"))->finished_unix_ms + 1;
  ASSERT_TRUE(store->PurgeFinishedBefore(cutoff).ok());

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM jobs WHERE request_id = 'gone'"), 0);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM payloads WHERE request_id = 'gone'"), 0);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM results WHERE request_id = 'gone'"), 0);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM payloads"), 2);
  EXPECT_EQ(Count(db, "SELECT COUNT(*) FROM results"), 1);
  sqlite3_close(db);
  EXPECT_TRUE((*store->Get("kept-running"))->payload == RandomBytes(1u << 20, 6));
  EXPECT_EQ((*store->Get("kept-unpublished"))->result, "r");

  // The purged id can be accepted again as a new request.
  auto again = store->Accept(Request("gone", "new payload"));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_TRUE(again->is_new);
  EXPECT_EQ((*store->Get("gone"))->payload, "new payload");
}

// A child process accepts requests and reports each id the store acknowledged over a pipe; it is
// killed with SIGKILL while it is still writing. Every acknowledged request must be in the store
// when it is reopened, intact, and nothing that was never attempted may appear.
TEST_F(JobStoreTest, KillDashNineKeepsEveryAcknowledgedRequest) {
  constexpr int kRequests = 200;
  constexpr int kKillAfter = 60;
  constexpr size_t kPayloadBytes = 256 << 10;  // big enough that a kill lands inside a write
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(fds[0]);
    auto store = OpenSqliteJobStore(path_);
    if (!store.ok()) _exit(2);
    for (int i = 0; i < kRequests; ++i) {
      auto out = (*store)->Accept(Request(KillTestId(i), RandomBytes(kPayloadBytes, i)));
      if (!out.ok()) _exit(3);
      const int32_t id = i;
      if (write(fds[1], &id, sizeof id) != sizeof id) _exit(4);
    }
    _exit(0);
  }
  close(fds[1]);
  std::vector<int32_t> acknowledged;
  int32_t id;
  while (read(fds[0], &id, sizeof id) == sizeof id) {
    acknowledged.push_back(id);
    if (acknowledged.size() == static_cast<size_t>(kKillAfter)) kill(child, SIGKILL);
  }
  close(fds[0]);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  if (WIFEXITED(status)) {
    // The child outran the kill; the durability check below still holds, but say so.
    ASSERT_EQ(WEXITSTATUS(status), 0) << "child failed before being killed";
    std::printf("note: the child finished all %d requests before SIGKILL landed\n", kRequests);
  } else {
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_EQ(WTERMSIG(status), SIGKILL);
  }
  ASSERT_GE(acknowledged.size(), static_cast<size_t>(kKillAfter));
  std::printf("acknowledged %zu of %d before the kill\n", acknowledged.size(), kRequests);

  auto store = OpenStore();
  ASSERT_NE(store, nullptr);
  for (int32_t i : acknowledged) {
    auto got = store->Get(KillTestId(i));
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    ASSERT_TRUE(got->has_value()) << "acknowledged request k" << i << " was lost";
    EXPECT_TRUE((*got)->payload == RandomBytes(kPayloadBytes, i)) << "payload of k" << i;
  }
  // At most the one request in flight at the kill may be stored without its acknowledgement.
  auto unfinished = store->Unfinished();
  ASSERT_TRUE(unfinished.ok());
  EXPECT_GE(unfinished->size(), acknowledged.size());
  EXPECT_LE(unfinished->size(), acknowledged.size() + 1);
  for (size_t i = 0; i < unfinished->size(); ++i) {
    EXPECT_EQ((*unfinished)[i].request_id, KillTestId(static_cast<int>(i)))
        << "oldest first, no gaps";
  }
}

}  // namespace
}  // namespace servotune::server
