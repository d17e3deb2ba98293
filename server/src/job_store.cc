#include "job_store.h"

#include <sqlite3.h>

#include <chrono>
#include <mutex>
#include <string_view>
#include <utility>

namespace servotune::server {

const char* JobStateName(JobState s) {
  switch (s) {
    case JobState::kAccepted:
      return "accepted";
    case JobState::kRunning:
      return "running";
    case JobState::kDone:
      return "done";
    case JobState::kFailed:
      return "failed";
    case JobState::kCancelled:
      return "cancelled";
    case JobState::kRejected:
      return "rejected";
  }
  return "unknown";
}

namespace {

// The schema this code reads and writes. Version 1 kept the payload and result blobs inside the
// jobs rows, so every state change rewrote them (SQLite rewrites a whole record on UPDATE, overflow
// pages included); it is refused with a message rather than migrated. A store written by a newer
// server is refused rather than misread.
constexpr int kSchemaVersion = 2;

// A jobs row holds only the small columns; the payload and result bytes live in tables of their own
// so MarkRunning, Finish's state change and MarkPublished never touch a blob. A job without a
// result has no results row. States are stored by name so the file reads well in the sqlite3 shell.
constexpr const char* kSchema = R"sql(
CREATE TABLE jobs (
  request_id       TEXT NOT NULL UNIQUE,
  client_id        TEXT NOT NULL,
  plugin           TEXT NOT NULL,
  payload_type     TEXT NOT NULL,
  deadline_unix_ms INTEGER NOT NULL,
  priority         INTEGER NOT NULL,
  machine_id       TEXT NOT NULL,
  state            TEXT NOT NULL CHECK (state IN
                     ('accepted', 'running', 'done', 'failed', 'cancelled', 'rejected')),
  error_code       INTEGER NOT NULL DEFAULT 0,
  message          TEXT NOT NULL DEFAULT '',
  field            TEXT NOT NULL DEFAULT '',
  result_type      TEXT NOT NULL DEFAULT '',
  published        INTEGER NOT NULL DEFAULT 0,
  attempts         INTEGER NOT NULL DEFAULT 0,
  accepted_unix_ms INTEGER NOT NULL,
  finished_unix_ms INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE payloads (request_id TEXT PRIMARY KEY, bytes BLOB NOT NULL);
CREATE TABLE results (request_id TEXT PRIMARY KEY, bytes BLOB NOT NULL);
CREATE INDEX jobs_unfinished ON jobs (state)
  WHERE state IN ('accepted', 'running');
CREATE INDEX jobs_unpublished ON jobs (finished_unix_ms)
  WHERE published = 0 AND state NOT IN ('accepted', 'running');
CREATE INDEX jobs_finished ON jobs (finished_unix_ms)
  WHERE state NOT IN ('accepted', 'running');
)sql";

// Column list shared by every SELECT of whole records, in the order ReadRecord expects, with the
// FROM clause that joins the blobs back. The rowid (insertion order) is what "oldest first" means.
#define SERVOTUNE_JOB_COLUMNS                                                                     \
  "j.request_id, j.client_id, j.plugin, j.payload_type, p.bytes, j.deadline_unix_ms, "            \
  "j.priority, j.machine_id, j.state, j.error_code, j.message, j.field, j.result_type, r.bytes, " \
  "j.published, j.attempts, j.accepted_unix_ms, j.finished_unix_ms "                              \
  "FROM jobs j LEFT JOIN payloads p ON p.request_id = j.request_id "                              \
  "LEFT JOIN results r ON r.request_id = j.request_id"

// Every finished and published job that finished before ?1 (what PurgeFinishedBefore deletes).
#define SERVOTUNE_PURGEABLE                                                 \
  "SELECT request_id FROM jobs WHERE state NOT IN ('accepted', 'running') " \
  "AND published = 1 AND finished_unix_ms < ?1"

int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

bool ParseState(std::string_view name, JobState* state) {
  for (JobState s : {JobState::kAccepted, JobState::kRunning, JobState::kDone, JobState::kFailed,
                     JobState::kCancelled, JobState::kRejected}) {
    if (name == JobStateName(s)) {
      *state = s;
      return true;
    }
  }
  return false;
}

bool IsFinal(JobState s) { return s != JobState::kAccepted && s != JobState::kRunning; }

// One prepared statement, finalized with its owner.
class Statement {
 public:
  Statement() = default;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() { sqlite3_finalize(stmt_); }

  int Prepare(sqlite3* db, const char* sql) {
    return sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

// Resets a cached statement and drops its bindings when a use ends, so bound buffers (which are
// bound SQLITE_STATIC, without a copy) are never referenced after the call that owns them returns.
class StatementUse {
 public:
  explicit StatementUse(const Statement& s) : stmt_(s.get()) {}
  StatementUse(const StatementUse&) = delete;
  StatementUse& operator=(const StatementUse&) = delete;
  ~StatementUse() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  sqlite3_stmt* get() const { return stmt_; }

  int Text(int i, std::string_view s) {
    return sqlite3_bind_text64(stmt_, i, s.data(), s.size(), SQLITE_STATIC, SQLITE_UTF8);
  }
  // A zero-length blob is bound as x'' (sqlite3_bind_blob with no bytes would bind NULL).
  int Blob(int i, std::string_view b) {
    if (b.empty()) return sqlite3_bind_zeroblob(stmt_, i, 0);
    return sqlite3_bind_blob64(stmt_, i, b.data(), b.size(), SQLITE_STATIC);
  }
  int Int(int i, int64_t v) { return sqlite3_bind_int64(stmt_, i, v); }

 private:
  sqlite3_stmt* stmt_;
};

std::string ColumnBytes(sqlite3_stmt* stmt, int i) {
  const void* data = sqlite3_column_blob(stmt, i);
  const int size = sqlite3_column_bytes(stmt, i);
  if (data == nullptr || size <= 0) return {};
  return std::string(static_cast<const char*>(data), static_cast<size_t>(size));
}

std::string ColumnText(sqlite3_stmt* stmt, int i) {
  const unsigned char* text = sqlite3_column_text(stmt, i);
  const int size = sqlite3_column_bytes(stmt, i);
  if (text == nullptr || size <= 0) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<size_t>(size));
}

// The connection, closed after every statement member (declared after it) is finalized.
class Connection {
 public:
  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection() { sqlite3_close_v2(db_); }
  sqlite3** out() { return &db_; }
  operator sqlite3*() const { return db_; }  // NOLINT: reads like the C API

 private:
  sqlite3* db_ = nullptr;
};

}  // namespace

struct JobStore::Impl {
  std::string path;
  Connection db;
  // One connection serves every thread; the mutex makes each public call (and so each
  // transaction) atomic with respect to the others. SQLite itself is opened NOMUTEX.
  mutable std::mutex mu;

  // Cached prepared statements (SQLITE_PREPARE_PERSISTENT).
  Statement begin, commit, rollback;
  Statement insert, insert_payload, insert_result, select_one, select_state, set_running, finish,
      set_published, unfinished, unpublished, count_by_state, purge_payloads, purge_results,
      purge_jobs;

  Status Error(int rc, std::string_view what) const {
    std::string message = "job store '" + path + "': " + std::string(what) + ": ";
    message += db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    message += " (sqlite code " + std::to_string(rc) + ")";
    return {StatusCode::kInternal, std::move(message)};
  }

  Status Exec(const char* sql, std::string_view what) const {
    char* err = nullptr;
    const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
    if (rc == SQLITE_OK) return Status::Ok();
    std::string message = "job store '" + path + "': " + std::string(what) + ": " +
                          (err != nullptr ? err : sqlite3_errstr(rc));
    sqlite3_free(err);
    return {StatusCode::kInternal, std::move(message)};
  }

  // Runs a statement that returns no rows.
  Status Step(StatementUse& use, std::string_view what) const {
    const int rc = sqlite3_step(use.get());
    if (rc != SQLITE_DONE) return Error(rc, what);
    return Status::Ok();
  }

  Status ReadRecord(sqlite3_stmt* stmt, JobRecord* r) const {
    r->request_id = ColumnText(stmt, 0);
    r->client_id = ColumnText(stmt, 1);
    r->plugin = ColumnText(stmt, 2);
    r->payload_type = ColumnText(stmt, 3);
    r->payload = ColumnBytes(stmt, 4);
    r->deadline_unix_ms = sqlite3_column_int64(stmt, 5);
    r->priority = sqlite3_column_int(stmt, 6);
    r->machine_id = ColumnText(stmt, 7);
    const std::string state = ColumnText(stmt, 8);
    if (!ParseState(state, &r->state)) {
      return {StatusCode::kInternal, "job store '" + path + "': request '" + r->request_id +
                                         "' has unknown state '" + state + "'"};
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

  StatusOr<std::vector<JobRecord>> ReadAll(const Statement& s, std::string_view what) const {
    StatementUse use(s);
    std::vector<JobRecord> records;
    for (;;) {
      const int rc = sqlite3_step(use.get());
      if (rc == SQLITE_DONE) break;
      if (rc != SQLITE_ROW) return Error(rc, what);
      JobRecord r;
      if (Status st = ReadRecord(use.get(), &r); !st.ok()) return st;
      records.push_back(std::move(r));
    }
    return records;
  }

  StatusOr<std::optional<JobRecord>> GetLocked(const std::string& request_id) const {
    StatementUse use(select_one);
    use.Text(1, request_id);
    const int rc = sqlite3_step(use.get());
    if (rc == SQLITE_DONE) return std::optional<JobRecord>();
    if (rc != SQLITE_ROW) return Error(rc, "reading request '" + request_id + "'");
    JobRecord r;
    if (Status st = ReadRecord(use.get(), &r); !st.ok()) return st;
    return std::optional<JobRecord>(std::move(r));
  }

  // Why an UPDATE that expected an unfinished row changed nothing: unknown id, or already final.
  // Reads the state column only, not the blobs.
  Status NotUpdatable(const std::string& request_id, std::string_view action) const {
    StatementUse use(select_state);
    use.Text(1, request_id);
    const int rc = sqlite3_step(use.get());
    if (rc == SQLITE_DONE) {
      return {StatusCode::kNotFound, "no request '" + request_id + "' in the job store",
              "request_id"};
    }
    if (rc != SQLITE_ROW) return Error(rc, "reading request '" + request_id + "'");
    return {StatusCode::kInvalidArgument,
            "cannot " + std::string(action) + " request '" + request_id + "': it is already " +
                ColumnText(use.get(), 0),
            "request_id"};
  }

  Status Transaction(const Statement& s, std::string_view what) const {
    StatementUse use(s);
    return Step(use, what);
  }

  // Commits when `st` is ok, rolls back otherwise; returns the first error.
  Status End(Status st, std::string_view what) const {
    if (st.ok()) st = Transaction(commit, what);
    if (!st.ok()) Transaction(rollback, "rolling back");
    return st;
  }
};

StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& path,
                                                   const JobStoreOptions& options) {
  std::unique_ptr<JobStore> store(new JobStore());
  store->impl_ = std::make_unique<Impl>();
  Impl& s = *store->impl_;
  s.path = path;
  if (path.empty()) {
    return InvalidArgument("job_store", "the job store path is empty");
  }

  int rc =
      sqlite3_open_v2(path.c_str(), s.db.out(),
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    return InvalidArgument(
        "job_store", "cannot open job store '" + path +
                         "': " + (s.db != nullptr ? sqlite3_errmsg(s.db) : sqlite3_errstr(rc)));
  }
  sqlite3_extended_result_codes(s.db, 1);
  // Another process (a second server, the sqlite3 shell) may hold the write lock briefly.
  sqlite3_busy_timeout(s.db, 5000);

  // 16 KiB pages for a new store (an existing file keeps its own; SQLite cannot change it in WAL
  // mode). A 7 MB blob is then ~450 overflow pages instead of ~1800, and the default checkpoint
  // threshold of 1000 WAL pages becomes 16 MB instead of 4 MB, so a multi-megabyte request is not
  // followed by a checkpoint at almost every commit. Measured by tests/bench/job_store_bench: the
  // life of a 7 MB request with a 7 MB result takes ~33 ms instead of 120-160 ms with 4 KiB pages;
  // a 1 KB request 1.1-1.3 ms instead of 0.4-0.6 ms (4x the bytes per WAL frame; the time is I/O
  // wait, not CPU). With 16 KiB pages a larger cache_size, or a wal_autocheckpoint of 250 or 4000
  // pages, measured no better; both keep their defaults.
  if (Status st = s.Exec("PRAGMA page_size=16384", "setting the page size"); !st.ok()) return st;
  // The first statement is where SQLite reads the file: a file that is not a database fails here.
  {
    sqlite3_stmt* stmt = nullptr;
    rc = sqlite3_prepare_v2(s.db, "PRAGMA journal_mode=WAL", -1, &stmt, nullptr);
    if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
    std::string mode = (rc == SQLITE_ROW) ? ColumnText(stmt, 0) : "";
    const std::string err = sqlite3_errmsg(s.db);
    sqlite3_finalize(stmt);
    if (rc != SQLITE_ROW) {
      return InvalidArgument("job_store", "cannot use '" + path + "' as the job store: " + err);
    }
    if (mode != "wal") {
      return InvalidArgument("job_store", "job store '" + path +
                                              "' cannot be put in WAL mode (journal mode is '" +
                                              mode + "'); is it on a network file system?");
    }
  }
  // In WAL mode, NORMAL fsyncs only at checkpoints: a committed transaction survives a crash or
  // kill -9 of this process (it is in the OS page cache), but not a power loss or kernel panic.
  // FULL fsyncs the WAL on every commit and survives those too, at a cost per commit.
  if (Status st =
          s.Exec(options.synchronous_full ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL",
                 "setting synchronous");
      !st.ok()) {
    return st;
  }
  if (Status st = s.Exec("BEGIN IMMEDIATE", "creating the schema"); !st.ok()) return st;
  Status schema = s.Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)",
                         "creating the schema");
  int version = -1;
  if (schema.ok()) {
    sqlite3_stmt* stmt = nullptr;
    rc = sqlite3_prepare_v2(s.db, "SELECT MAX(version) FROM schema_version", -1, &stmt, nullptr);
    if (rc == SQLITE_OK) rc = sqlite3_step(stmt);
    if (rc == SQLITE_ROW) {
      version = sqlite3_column_type(stmt, 0) == SQLITE_NULL ? 0 : sqlite3_column_int(stmt, 0);
    } else {
      schema = s.Error(rc, "reading the schema version");
    }
    sqlite3_finalize(stmt);
  }
  if (schema.ok() && version == 0) {  // a new store
    schema = s.Exec(kSchema, "creating the schema");
    if (schema.ok()) {
      schema = s.Exec(
          ("INSERT INTO schema_version (version) VALUES (" + std::to_string(kSchemaVersion) + ")")
              .c_str(),
          "writing the schema version");
    }
    version = kSchemaVersion;
  }
  if (schema.ok() && version != kSchemaVersion) {
    std::string message = "job store '" + path + "' has schema version " + std::to_string(version) +
                          "; this server reads version " + std::to_string(kSchemaVersion);
    if (version < kSchemaVersion) {
      message +=
          " (version 1 kept payloads inside the jobs table and is not migrated: finish "
          "its jobs with the older server, or move the file away to start a new store)";
    }
    schema = InvalidArgument("job_store", std::move(message));
  }
  if (!schema.ok()) {
    s.Exec("ROLLBACK", "rolling back");
    return schema;
  }
  if (Status st = s.Exec("COMMIT", "creating the schema"); !st.ok()) return st;

  struct {
    Statement* stmt;
    const char* sql;
  } const statements[] = {
      {&s.begin, "BEGIN IMMEDIATE"},
      {&s.commit, "COMMIT"},
      {&s.rollback, "ROLLBACK"},
      {&s.insert,
       "INSERT OR IGNORE INTO jobs (request_id, client_id, plugin, payload_type, "
       "deadline_unix_ms, priority, machine_id, state, accepted_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'accepted', ?8)"},
      {&s.insert_payload, "INSERT INTO payloads (request_id, bytes) VALUES (?1, ?2)"},
      // REPLACE: a results row left by a job that was purged and accepted again cannot block it.
      {&s.insert_result, "INSERT OR REPLACE INTO results (request_id, bytes) VALUES (?1, ?2)"},
      {&s.select_one, "SELECT " SERVOTUNE_JOB_COLUMNS " WHERE j.request_id = ?1"},
      {&s.select_state, "SELECT state FROM jobs WHERE request_id = ?1"},
      {&s.set_running,
       "UPDATE jobs SET state = 'running', attempts = attempts + 1 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&s.finish,
       "UPDATE jobs SET state = ?2, error_code = ?3, message = ?4, field = ?5, result_type = ?6, "
       "published = 0, finished_unix_ms = ?7 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&s.set_published, "UPDATE jobs SET published = 1 WHERE request_id = ?1"},
      {&s.unfinished, "SELECT " SERVOTUNE_JOB_COLUMNS
                      " WHERE j.state IN ('accepted', 'running') ORDER BY j.rowid"},
      {&s.unpublished, "SELECT " SERVOTUNE_JOB_COLUMNS
                       " WHERE j.published = 0 AND j.state NOT IN ('accepted', 'running') "
                       "ORDER BY j.finished_unix_ms, j.rowid"},
      {&s.count_by_state, "SELECT state, COUNT(*) FROM jobs GROUP BY state ORDER BY state"},
      {&s.purge_payloads, "DELETE FROM payloads WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
      {&s.purge_results, "DELETE FROM results WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
      {&s.purge_jobs, "DELETE FROM jobs WHERE request_id IN (" SERVOTUNE_PURGEABLE ")"},
  };
  for (const auto& [stmt, sql] : statements) {
    rc = stmt->Prepare(s.db, sql);
    if (rc != SQLITE_OK) return s.Error(rc, std::string("preparing '") + sql + "'");
  }
  return store;
}

JobStore::~JobStore() = default;

StatusOr<JobStore::AcceptOutcome> JobStore::Accept(JobRecord request) {
  if (request.request_id.empty()) {
    return InvalidArgument("request_id", "the request id is empty");
  }
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  // INSERT OR IGNORE then (for a duplicate) SELECT in one write transaction: of two servers
  // accepting the same id, one inserts and both get the same first record.
  if (Status st = s.Transaction(s.begin, "starting a transaction"); !st.ok()) return st;
  const std::string what = "accepting request '" + request.request_id + "'";
  AcceptOutcome outcome;
  Status st;
  {
    StatementUse use(s.insert);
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
    st = s.Step(use, what);
    outcome.is_new = st.ok() && sqlite3_changes(s.db) == 1;
  }
  if (outcome.is_new) {
    StatementUse use(s.insert_payload);
    use.Text(1, request.request_id);
    use.Blob(2, request.payload);
    st = s.Step(use, what);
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
    auto stored = s.GetLocked(request.request_id);
    if (!stored.ok()) {
      st = stored.status();
    } else if (!stored->has_value()) {
      st = {StatusCode::kInternal,
            "job store '" + s.path + "': request '" + request.request_id + "' vanished on insert"};
    } else {
      outcome.record = std::move(**stored);
    }
  }
  if (Status end = s.End(std::move(st), "committing request '" + request.request_id + "'");
      !end.ok()) {
    return end;
  }
  return outcome;
}

Status JobStore::MarkRunning(const std::string& request_id) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  StatementUse use(s.set_running);
  use.Text(1, request_id);
  if (Status st = s.Step(use, "marking request '" + request_id + "' running"); !st.ok()) return st;
  if (sqlite3_changes(s.db) == 0) return s.NotUpdatable(request_id, "start");
  return Status::Ok();
}

Status JobStore::Finish(const std::string& request_id, JobState state, int32_t error_code,
                        const std::string& message, const std::string& field,
                        const std::string& result_type, const std::string& result) {
  if (!IsFinal(state)) {
    return InvalidArgument(
        "state", std::string("Finish needs a final state, not '") + JobStateName(state) + "'");
  }
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  const std::string what = "finishing request '" + request_id + "'";
  if (Status st = s.Transaction(s.begin, "starting a transaction"); !st.ok()) return st;
  Status st;
  bool finished = false;
  {
    StatementUse use(s.finish);
    use.Text(1, request_id);
    use.Text(2, JobStateName(state));
    use.Int(3, error_code);
    use.Text(4, message);
    use.Text(5, field);
    use.Text(6, result_type);
    use.Int(7, NowUnixMs());
    st = s.Step(use, what);
    finished = st.ok() && sqlite3_changes(s.db) == 1;
  }
  if (finished && !result.empty()) {
    StatementUse use(s.insert_result);
    use.Text(1, request_id);
    use.Blob(2, result);
    st = s.Step(use, what);
  }
  if (st.ok() && !finished) st = s.NotUpdatable(request_id, "finish");
  return s.End(std::move(st), what);
}

Status JobStore::MarkPublished(const std::string& request_id) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  StatementUse use(s.set_published);
  use.Text(1, request_id);
  if (Status st = s.Step(use, "marking request '" + request_id + "' published"); !st.ok()) {
    return st;
  }
  if (sqlite3_changes(s.db) == 0) {
    return {StatusCode::kNotFound, "no request '" + request_id + "' in the job store",
            "request_id"};
  }
  return Status::Ok();
}

StatusOr<std::optional<JobRecord>> JobStore::Get(const std::string& request_id) const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->GetLocked(request_id);
}

StatusOr<std::vector<JobRecord>> JobStore::Unfinished() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->ReadAll(impl_->unfinished, "listing unfinished requests");
}

StatusOr<std::vector<JobRecord>> JobStore::Unpublished() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->ReadAll(impl_->unpublished, "listing unpublished results");
}

StatusOr<std::vector<std::pair<JobState, int64_t>>> JobStore::CountByState() const {
  const Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  StatementUse use(s.count_by_state);
  std::vector<std::pair<JobState, int64_t>> counts;
  for (;;) {
    const int rc = sqlite3_step(use.get());
    if (rc == SQLITE_DONE) break;
    if (rc != SQLITE_ROW) return s.Error(rc, "counting requests");
    JobState state;
    const std::string name = ColumnText(use.get(), 0);
    if (!ParseState(name, &state)) {
      return Status(StatusCode::kInternal,
                    "job store '" + s.path + "': unknown state '" + name + "'");
    }
    counts.emplace_back(state, sqlite3_column_int64(use.get(), 1));
  }
  return counts;
}

Status JobStore::PurgeFinishedBefore(int64_t unix_ms) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  if (Status st = s.Transaction(s.begin, "starting a transaction"); !st.ok()) return st;
  Status st;
  // The blobs first: their rows are found through the jobs rows deleted last.
  for (const Statement* purge : {&s.purge_payloads, &s.purge_results, &s.purge_jobs}) {
    StatementUse use(*purge);
    use.Int(1, unix_ms);
    st = s.Step(use, "purging finished requests");
    if (!st.ok()) break;
  }
  return s.End(std::move(st), "purging finished requests");
}

}  // namespace servotune::server
