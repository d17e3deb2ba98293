#include "sqlite_job_store.h"

#include <mutex>
#include <string_view>
#include <utility>

#include "servotune/sdk/clock.h"
#include "sqlite_job_store_schema.h"
#include "sqlite_statement.h"

namespace servotune::server {
namespace {

using sqlite::ColumnBytes;
using sqlite::ColumnText;
using sqlite::Connection;
using sqlite::kSchema;
using sqlite::kSchemaVersion;
using sqlite::Statement;
using sqlite::StatementUse;

class SqliteJobStore final : public JobStore {
 public:
  explicit SqliteJobStore(std::string path) : path_(std::move(path)) {}

  // Opens the connection, sets its pragmas, creates or checks the schema, prepares the
  // statements.
  Status Open(const SqliteJobStoreOptions& options);

  StatusOr<AcceptOutcome> Accept(JobRecord request) override;
  Status MarkRunning(const std::string& request_id) override;
  Status Finish(const std::string& request_id, const JobOutcome& outcome) override;
  Status MarkPublished(const std::string& request_id) override;
  StatusOr<std::optional<JobRecord>> Get(const std::string& request_id) const override;
  StatusOr<std::vector<JobRecord>> Unfinished() const override;
  StatusOr<std::vector<JobRecord>> Unpublished() const override;
  StatusOr<std::vector<std::pair<DesignState, int64_t>>> CountByState() const override;
  Status PurgeFinishedBefore(int64_t unix_ms) override;

 private:
  Status OpenConnection();
  Status SetPragmas(const SqliteJobStoreOptions& options);
  Status CreateOrCheckSchema();
  Status PrepareStatements();

  Status Error(int rc, std::string_view what) const;
  Status Exec(const char* sql, std::string_view what) const;
  Status Step(StatementUse& use, std::string_view what) const;
  Status ReadRecord(sqlite3_stmt* stmt, JobRecord* r) const;
  StatusOr<std::vector<JobRecord>> ReadAll(const Statement& s, std::string_view what) const;
  StatusOr<std::optional<JobRecord>> GetLocked(const std::string& request_id) const;
  Status NotUpdatable(const std::string& request_id, std::string_view action) const;
  Status Transaction(const Statement& s, std::string_view what) const;
  Status End(Status st, std::string_view what) const;

  std::string path_;
  Connection db_;
  // One connection serves every thread; the mutex makes each public call (and so each
  // transaction) atomic with respect to the others. SQLite itself is opened NOMUTEX.
  mutable std::mutex mu_;

  // Cached prepared statements (SQLITE_PREPARE_PERSISTENT), declared after the connection so they
  // are finalized before it closes.
  Statement begin_, commit_, rollback_;
  Statement insert_, insert_payload_, insert_result_, select_one_, select_state_, set_running_,
      finish_, set_published_, unfinished_, unpublished_, count_by_state_, purge_payloads_,
      purge_results_, purge_jobs_;
};

Status SqliteJobStore::Error(int rc, std::string_view what) const {
  std::string message = "job store '" + path_ + "': " + std::string(what) + ": ";
  message += db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  message += " (sqlite code " + std::to_string(rc) + ")";
  return Internal(std::move(message));
}

Status SqliteJobStore::Exec(const char* sql, std::string_view what) const {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc == SQLITE_OK) return Status::Ok();
  std::string message = "job store '" + path_ + "': " + std::string(what) + ": " +
                        (err != nullptr ? err : sqlite3_errstr(rc));
  sqlite3_free(err);
  return Internal(std::move(message));
}

// Runs a statement that returns no rows.
Status SqliteJobStore::Step(StatementUse& use, std::string_view what) const {
  const int rc = sqlite3_step(use.get());
  if (rc != SQLITE_DONE) return Error(rc, what);
  return Status::Ok();
}

Status SqliteJobStore::ReadRecord(sqlite3_stmt* stmt, JobRecord* r) const {
  r->request_id = ColumnText(stmt, 0);
  r->client_id = ColumnText(stmt, 1);
  r->plugin = ColumnText(stmt, 2);
  r->payload_type = ColumnText(stmt, 3);
  r->payload = ColumnBytes(stmt, 4);
  r->deadline_unix_ms = sqlite3_column_int64(stmt, 5);
  r->priority = sqlite3_column_int(stmt, 6);
  r->machine_id = ColumnText(stmt, 7);
  const std::string state = ColumnText(stmt, 8);
  if (!bus::ParseDesignState(state, &r->state)) {
    return Internal("job store '" + path_ + "': request '" + r->request_id +
                    "' has unknown state '" + state + "'");
  }
  r->error_code = sqlite3_column_int(stmt, 9);
  r->message = ColumnText(stmt, 10);
  r->field = ColumnText(stmt, 11);
  r->result_type = ColumnText(stmt, 12);
  r->result = ColumnBytes(stmt, 13);
  r->published = sqlite3_column_int(stmt, 14) != 0;
  r->attempts = sqlite3_column_int(stmt, 15);
  r->accepted_unix_ms = sqlite3_column_int64(stmt, 16);
  r->finished_unix_ms = sqlite3_column_int64(stmt, 17);
  return Status::Ok();
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::ReadAll(const Statement& s,
                                                         std::string_view what) const {
  StatementUse use(s);
  std::vector<JobRecord> records;
  for (;;) {
    const int rc = sqlite3_step(use.get());
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) return Error(rc, what);
    JobRecord r;
    RETURN_IF_ERROR(ReadRecord(use.get(), &r));
    records.push_back(std::move(r));
  }
  return records;
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::GetLocked(const std::string& request_id) const {
  StatementUse use(select_one_);
  use.Text(1, request_id);
  const int rc = sqlite3_step(use.get());
  if (rc == SQLITE_DONE) return std::optional<JobRecord>();
  if (rc != SQLITE_ROW) return Error(rc, "reading request '" + request_id + "'");
  JobRecord r;
  RETURN_IF_ERROR(ReadRecord(use.get(), &r));
  return std::optional<JobRecord>(std::move(r));
}

// Why an UPDATE that expected an unfinished row changed nothing: unknown id, or already final.
// Reads the state column only, not the blobs.
Status SqliteJobStore::NotUpdatable(const std::string& request_id, std::string_view action) const {
  StatementUse use(select_state_);
  use.Text(1, request_id);
  const int rc = sqlite3_step(use.get());
  if (rc == SQLITE_DONE) {
    return NotFound("request_id", "no request '" + request_id + "' in the job store");
  }
  if (rc != SQLITE_ROW) return Error(rc, "reading request '" + request_id + "'");
  return InvalidArgument("request_id", "cannot " + std::string(action) + " request '" + request_id +
                                           "': it is already " + ColumnText(use.get(), 0));
}

Status SqliteJobStore::Transaction(const Statement& s, std::string_view what) const {
  StatementUse use(s);
  return Step(use, what);
}

// Commits when `st` is ok, rolls back otherwise; returns the first error.
Status SqliteJobStore::End(Status st, std::string_view what) const {
  if (st.ok()) st = Transaction(commit_, what);
  if (!st.ok()) Transaction(rollback_, "rolling back");
  return st;
}

Status SqliteJobStore::Open(const SqliteJobStoreOptions& options) {
  if (path_.empty()) return InvalidArgument("job_store", "the job store path is empty");
  RETURN_IF_ERROR(OpenConnection());
  RETURN_IF_ERROR(SetPragmas(options));
  RETURN_IF_ERROR(CreateOrCheckSchema());
  return PrepareStatements();
}

Status SqliteJobStore::OpenConnection() {
  const int rc =
      sqlite3_open_v2(path_.c_str(), db_.out(),
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    return InvalidArgument("job_store",
                           "cannot open job store '" + path_ +
                               "': " + (db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc)));
  }
  sqlite3_extended_result_codes(db_, 1);
  // Another process (a second server, the sqlite3 shell) may hold the write lock briefly.
  sqlite3_busy_timeout(db_, 5000);
  return Status::Ok();
}

Status SqliteJobStore::SetPragmas(const SqliteJobStoreOptions& options) {
  // 16 KiB pages for a new store (an existing file keeps its own; SQLite cannot change it in WAL
  // mode). A 7 MB blob is then ~450 overflow pages instead of ~1800, and the default checkpoint
  // threshold of 1000 WAL pages becomes 16 MB instead of 4 MB, so a multi-megabyte request is not
  // followed by a checkpoint at almost every commit. Measured by tests/bench/job_store_bench: the
  // life of a 7 MB request with a 7 MB result takes ~33 ms instead of 120-160 ms with 4 KiB pages;
  // a 1 KB request 1.1-1.3 ms instead of 0.4-0.6 ms (4x the bytes per WAL frame; the time is I/O
  // wait, not CPU). With 16 KiB pages a larger cache_size, or a wal_autocheckpoint of 250 or 4000
  // pages, measured no better; both keep their defaults.
  RETURN_IF_ERROR(Exec("PRAGMA page_size=16384", "setting the page size"));
  // The first statement is where SQLite reads the file: a file that is not a database fails here.
  sqlite3_stmt* stmt = nullptr;
  int rc = sqlite3_prepare_v2(db_, "PRAGMA journal_mode=WAL", -1, &stmt, nullptr);
  if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
  const std::string mode = (rc == SQLITE_ROW) ? ColumnText(stmt, 0) : "";
  const std::string err = sqlite3_errmsg(db_);
  sqlite3_finalize(stmt);
  if (rc != SQLITE_ROW) {
    return InvalidArgument("job_store", "cannot use '" + path_ + "' as the job store: " + err);
  }
  if (mode != "wal") {
    return InvalidArgument("job_store", "job store '" + path_ +
                                            "' cannot be put in WAL mode (journal mode is '" +
                                            mode + "'); is it on a network file system?");
  }
  // In WAL mode, NORMAL fsyncs only at checkpoints: a committed transaction survives a crash or
  // kill -9 of this process (it is in the OS page cache), but not a power loss or kernel panic.
  // FULL fsyncs the WAL on every commit and survives those too, at a cost per commit.
  return Exec(options.synchronous_full ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL",
              "setting synchronous");
}

Status SqliteJobStore::CreateOrCheckSchema() {
  RETURN_IF_ERROR(Exec("BEGIN IMMEDIATE", "creating the schema"));
  Status schema = Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)",
                       "creating the schema");
  int version = -1;
  if (schema.ok()) {
    sqlite3_stmt* stmt = nullptr;
    int rc = sqlite3_prepare_v2(db_, "SELECT MAX(version) FROM schema_version", -1, &stmt, nullptr);
    if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
    if (rc == SQLITE_ROW) {
      version = sqlite3_column_type(stmt, 0) == SQLITE_NULL ? 0 : sqlite3_column_int(stmt, 0);
    } else {
      schema = Error(rc, "reading the schema version");
    }
    sqlite3_finalize(stmt);
  }
  if (schema.ok() && version == 0) {  // a new store
    schema = Exec(kSchema, "creating the schema");
    if (schema.ok()) {
      schema = Exec(
          ("INSERT INTO schema_version (version) VALUES (" + std::to_string(kSchemaVersion) + ")")
              .c_str(),
          "writing the schema version");
    }
    version = kSchemaVersion;
  }
  if (schema.ok() && version != kSchemaVersion) {
    std::string message = "job store '" + path_ + "' has schema version " +
                          std::to_string(version) + "; this server reads version " +
                          std::to_string(kSchemaVersion);
    if (version < kSchemaVersion) {
      message +=
          " (version 1 kept payloads inside the jobs table and is not migrated: finish "
          "its jobs with the older server, or move the file away to start a new store)";
    }
    schema = InvalidArgument("job_store", std::move(message));
  }
  if (!schema.ok()) {
    Exec("ROLLBACK", "rolling back");
    return schema;
  }
  return Exec("COMMIT", "creating the schema");
}

Status SqliteJobStore::PrepareStatements() {
  struct {
    Statement* stmt;
    const char* sql;
  } const statements[] = {
      {&begin_, "BEGIN IMMEDIATE"},
      {&commit_, "COMMIT"},
      {&rollback_, "ROLLBACK"},
      {&insert_,
       "INSERT OR IGNORE INTO jobs (request_id, client_id, plugin, payload_type, "
       "deadline_unix_ms, priority, machine_id, state, accepted_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'accepted', ?8)"},
      {&insert_payload_, "INSERT INTO payloads (request_id, bytes) VALUES (?1, ?2)"},
      // REPLACE: a results row left by a job that was purged and accepted again cannot block it.
      {&insert_result_, "INSERT OR REPLACE INTO results (request_id, bytes) VALUES (?1, ?2)"},
      {&select_one_, "SELECT " SERVOTUNE_JOB_COLUMNS " WHERE j.request_id = ?1"},
      {&select_state_, "SELECT state FROM jobs WHERE request_id = ?1"},
      {&set_running_,
       "UPDATE jobs SET state = 'running', attempts = attempts + 1 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&finish_,
       "UPDATE jobs SET state = ?2, error_code = ?3, message = ?4, field = ?5, result_type = ?6, "
       "published = 0, finished_unix_ms = ?7 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&set_published_, "UPDATE jobs SET published = 1 WHERE request_id = ?1"},
      {&unfinished_, "SELECT " SERVOTUNE_JOB_COLUMNS
                     " WHERE j.state IN ('accepted', 'running') ORDER BY j.rowid"},
      {&unpublished_, "SELECT " SERVOTUNE_JOB_COLUMNS
                      " WHERE j.published = 0 AND j.state NOT IN ('accepted', 'running') "
                      "ORDER BY j.finished_unix_ms, j.rowid"},
      {&count_by_state_, "SELECT state, COUNT(*) FROM jobs GROUP BY state ORDER BY state"},
      {&purge_payloads_, "DELETE FROM payloads WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
      {&purge_results_, "DELETE FROM results WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
      {&purge_jobs_, "DELETE FROM jobs WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
  };
  for (const auto& [stmt, sql] : statements) {
    const int rc = stmt->Prepare(db_, sql);
    if (rc != SQLITE_OK) return Error(rc, std::string("preparing '") + sql + "'");
  }
  return Status::Ok();
}

StatusOr<JobStore::AcceptOutcome> SqliteJobStore::Accept(JobRecord request) {
  if (request.request_id.empty()) {
    return InvalidArgument("request_id", "the request id is empty");
  }
  std::lock_guard<std::mutex> lock(mu_);
  // INSERT OR IGNORE then (for a duplicate) SELECT in one write transaction: of two servers
  // accepting the same id, one inserts and both get the same first record.
  RETURN_IF_ERROR(Transaction(begin_, "starting a transaction"));
  const std::string what = "accepting request '" + request.request_id + "'";
  AcceptOutcome outcome;
  Status st;
  {
    StatementUse use(insert_);
    use.Text(1, request.request_id);
    use.Text(2, request.client_id);
    use.Text(3, request.plugin);
    use.Text(4, request.payload_type);
    use.Int(5, request.deadline_unix_ms);
    use.Int(6, request.priority);
    use.Text(7, request.machine_id);
    outcome.record.accepted_unix_ms =
        request.accepted_unix_ms != 0 ? request.accepted_unix_ms : NowUnixMs();
    use.Int(8, outcome.record.accepted_unix_ms);
    st = Step(use, what);
    outcome.is_new = st.ok() && sqlite3_changes(db_) == 1;
  }
  if (outcome.is_new) {
    StatementUse use(insert_payload_);
    use.Text(1, request.request_id);
    use.Blob(2, request.payload);
    st = Step(use, what);
  }
  if (st.ok() && outcome.is_new) {
    // What was just inserted, without reading the payload back (moved, not copied).
    // Only the request's fields were stored; the outcome fields start afresh.
    JobRecord& r = outcome.record;
    const int64_t accepted_unix_ms = r.accepted_unix_ms;
    r = JobRecord();
    r.request_id = request.request_id;
    r.client_id = std::move(request.client_id);
    r.plugin = std::move(request.plugin);
    r.payload_type = std::move(request.payload_type);
    r.payload = std::move(request.payload);
    r.deadline_unix_ms = request.deadline_unix_ms;
    r.priority = request.priority;
    r.machine_id = std::move(request.machine_id);
    r.accepted_unix_ms = accepted_unix_ms;
  } else if (st.ok()) {
    auto stored = GetLocked(request.request_id);
    if (!stored.ok()) {
      st = stored.status();
    } else if (!stored->has_value()) {
      st = Internal("job store '" + path_ + "': request '" + request.request_id +
                    "' vanished on insert");
    } else {
      outcome.record = std::move(**stored);
    }
  }
  RETURN_IF_ERROR(End(std::move(st), "committing request '" + request.request_id + "'"));
  return outcome;
}

Status SqliteJobStore::MarkRunning(const std::string& request_id) {
  std::lock_guard<std::mutex> lock(mu_);
  StatementUse use(set_running_);
  use.Text(1, request_id);
  RETURN_IF_ERROR(Step(use, "marking request '" + request_id + "' running"));
  if (sqlite3_changes(db_) == 0) return NotUpdatable(request_id, "start");
  return Status::Ok();
}

Status SqliteJobStore::Finish(const std::string& request_id, const JobOutcome& outcome) {
  if (!bus::IsFinal(outcome.state)) {
    return InvalidArgument("state", std::string("Finish needs a final state, not '") +
                                        bus::DesignStateName(outcome.state) + "'");
  }
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "finishing request '" + request_id + "'";
  RETURN_IF_ERROR(Transaction(begin_, "starting a transaction"));
  Status st;
  bool finished = false;
  {
    StatementUse use(finish_);
    use.Text(1, request_id);
    use.Text(2, bus::DesignStateName(outcome.state));
    use.Int(3, static_cast<int32_t>(outcome.error.code()));
    use.Text(4, outcome.error.message());
    use.Text(5, outcome.error.field());
    use.Text(6, outcome.result_type);
    use.Int(7, NowUnixMs());
    st = Step(use, what);
    finished = st.ok() && sqlite3_changes(db_) == 1;
  }
  if (finished && !outcome.result.empty()) {
    StatementUse use(insert_result_);
    use.Text(1, request_id);
    use.Blob(2, outcome.result);
    st = Step(use, what);
  }
  if (st.ok() && !finished) st = NotUpdatable(request_id, "finish");
  return End(std::move(st), what);
}

Status SqliteJobStore::MarkPublished(const std::string& request_id) {
  std::lock_guard<std::mutex> lock(mu_);
  StatementUse use(set_published_);
  use.Text(1, request_id);
  RETURN_IF_ERROR(Step(use, "marking request '" + request_id + "' published"));
  if (sqlite3_changes(db_) == 0) {
    return NotFound("request_id", "no request '" + request_id + "' in the job store");
  }
  return Status::Ok();
}

StatusOr<std::optional<JobRecord>> SqliteJobStore::Get(const std::string& request_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  return GetLocked(request_id);
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::Unfinished() const {
  std::lock_guard<std::mutex> lock(mu_);
  return ReadAll(unfinished_, "listing unfinished requests");
}

StatusOr<std::vector<JobRecord>> SqliteJobStore::Unpublished() const {
  std::lock_guard<std::mutex> lock(mu_);
  return ReadAll(unpublished_, "listing unpublished results");
}

StatusOr<std::vector<std::pair<DesignState, int64_t>>> SqliteJobStore::CountByState() const {
  std::lock_guard<std::mutex> lock(mu_);
  StatementUse use(count_by_state_);
  std::vector<std::pair<DesignState, int64_t>> counts;
  for (;;) {
    const int rc = sqlite3_step(use.get());
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) return Error(rc, "counting requests");
    DesignState state;
    const std::string name = ColumnText(use.get(), 0);
    if (!bus::ParseDesignState(name, &state)) {
      return Internal("job store '" + path_ + "': unknown state '" + name + "'");
    }
    counts.emplace_back(state, sqlite3_column_int64(use.get(), 1));
  }
  return counts;
}

Status SqliteJobStore::PurgeFinishedBefore(int64_t unix_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  RETURN_IF_ERROR(Transaction(begin_, "starting a transaction"));
  Status st;
  // The blobs first: their rows are found through the jobs rows deleted last.
  for (const Statement* purge : {&purge_payloads_, &purge_results_, &purge_jobs_}) {
    StatementUse use(*purge);
    use.Int(1, unix_ms);
    st = Step(use, "purging finished requests");
    if (!st.ok()) break;
  }
  return End(std::move(st), "purging finished requests");
}

}  // namespace

StatusOr<std::unique_ptr<JobStore>> OpenSqliteJobStore(const std::string& path,
                                                       const SqliteJobStoreOptions& options) {
  auto store = std::make_unique<SqliteJobStore>(path);
  RETURN_IF_ERROR(store->Open(options));
  return std::unique_ptr<JobStore>(std::move(store));
}

}  // namespace servotune::server
