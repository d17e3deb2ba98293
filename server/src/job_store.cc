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

// The schema this code reads and writes. A store written by a newer server is refused rather than
// misread; an older one would be migrated here.
constexpr int kSchemaVersion = 1;

// States are stored by name so the file reads well in the sqlite3 shell.
constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS jobs (
  request_id       TEXT NOT NULL UNIQUE,
  client_id        TEXT NOT NULL,
  plugin           TEXT NOT NULL,
  payload_type     TEXT NOT NULL,
  payload          BLOB NOT NULL,
  deadline_unix_ms INTEGER NOT NULL,
  priority         INTEGER NOT NULL,
  machine_id       TEXT NOT NULL,
  state            TEXT NOT NULL CHECK (state IN
                     ('accepted', 'running', 'done', 'failed', 'cancelled', 'rejected')),
  error_code       INTEGER NOT NULL DEFAULT 0,
  message          TEXT NOT NULL DEFAULT '',
  field            TEXT NOT NULL DEFAULT '',
  result_type      TEXT NOT NULL DEFAULT '',
  result           BLOB NOT NULL DEFAULT x'',
  published        INTEGER NOT NULL DEFAULT 0,
  attempts         INTEGER NOT NULL DEFAULT 0,
  accepted_unix_ms INTEGER NOT NULL,
  finished_unix_ms INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX IF NOT EXISTS jobs_unfinished ON jobs (state)
  WHERE state IN ('accepted', 'running');
CREATE INDEX IF NOT EXISTS jobs_unpublished ON jobs (finished_unix_ms)
  WHERE published = 0 AND state NOT IN ('accepted', 'running');
CREATE INDEX IF NOT EXISTS jobs_finished ON jobs (finished_unix_ms)
  WHERE state NOT IN ('accepted', 'running');
)sql";

// Column list shared by every SELECT, in the order ReadRecord expects. The rowid (insertion order)
// is what "oldest first" means.
#define SERVOTUNE_JOB_COLUMNS                                                          \
  "request_id, client_id, plugin, payload_type, payload, deadline_unix_ms, priority, " \
  "machine_id, state, error_code, message, field, result_type, result, published, "    \
  "attempts, accepted_unix_ms, finished_unix_ms"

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
  Statement insert, select_one, set_running, finish, set_published, unfinished, unpublished,
      count_by_state, purge;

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
  Status NotUpdatable(const std::string& request_id, std::string_view action) const {
    auto existing = GetLocked(request_id);
    if (!existing.ok()) return existing.status();
    if (!existing->has_value()) {
      return {StatusCode::kNotFound, "no request '" + request_id + "' in the job store",
              "request_id"};
    }
    return {StatusCode::kInvalidArgument,
            "cannot " + std::string(action) + " request '" + request_id + "': it is already " +
                JobStateName((*existing)->state),
            "request_id"};
  }

  Status Transaction(const Statement& s, std::string_view what) const {
    StatementUse use(s);
    return Step(use, what);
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
  Status schema = s.Exec(kSchema, "creating the schema");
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
  if (schema.ok() && version == 0) {
    schema =
        s.Exec("INSERT INTO schema_version (version) VALUES (1)", "writing the schema version");
    version = kSchemaVersion;
  }
  if (schema.ok() && version != kSchemaVersion) {
    schema = InvalidArgument("job_store", "job store '" + path + "' has schema version " +
                                              std::to_string(version) + "; this server reads " +
                                              std::to_string(kSchemaVersion));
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
       "INSERT OR IGNORE INTO jobs (request_id, client_id, plugin, payload_type, payload, "
       "deadline_unix_ms, priority, machine_id, state, accepted_unix_ms) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, 'accepted', ?9)"},
      {&s.select_one, "SELECT " SERVOTUNE_JOB_COLUMNS " FROM jobs WHERE request_id = ?1"},
      {&s.set_running,
       "UPDATE jobs SET state = 'running', attempts = attempts + 1 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&s.finish,
       "UPDATE jobs SET state = ?2, error_code = ?3, message = ?4, field = ?5, result_type = ?6, "
       "result = ?7, published = 0, finished_unix_ms = ?8 "
       "WHERE request_id = ?1 AND state IN ('accepted', 'running')"},
      {&s.set_published, "UPDATE jobs SET published = 1 WHERE request_id = ?1"},
      {&s.unfinished, "SELECT " SERVOTUNE_JOB_COLUMNS
                      " FROM jobs WHERE state IN ('accepted', 'running') ORDER BY rowid"},
      {&s.unpublished, "SELECT " SERVOTUNE_JOB_COLUMNS
                       " FROM jobs WHERE published = 0 AND state NOT IN ('accepted', 'running') "
                       "ORDER BY finished_unix_ms, rowid"},
      {&s.count_by_state, "SELECT state, COUNT(*) FROM jobs GROUP BY state ORDER BY state"},
      {&s.purge,
       "DELETE FROM jobs WHERE state NOT IN ('accepted', 'running') AND published = 1 "
       "AND finished_unix_ms < ?1"},
  };
  for (const auto& [stmt, sql] : statements) {
    rc = stmt->Prepare(s.db, sql);
    if (rc != SQLITE_OK) return s.Error(rc, std::string("preparing '") + sql + "'");
  }
  return store;
}

JobStore::~JobStore() = default;

StatusOr<JobStore::AcceptOutcome> JobStore::Accept(const JobRecord& request) {
  if (request.request_id.empty()) {
    return InvalidArgument("request_id", "the request id is empty");
  }
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.mu);
  // INSERT OR IGNORE then SELECT in one write transaction: of two servers accepting the same id,
  // one inserts and both read the same first record.
  if (Status st = s.Transaction(s.begin, "starting a transaction"); !st.ok()) return st;
  AcceptOutcome outcome;
  Status st;
  {
    StatementUse use(s.insert);
    use.Text(1, request.request_id);
    use.Text(2, request.client_id);
    use.Text(3, request.plugin);
    use.Text(4, request.payload_type);
    use.Blob(5, request.payload);
    use.Int(6, request.deadline_unix_ms);
    use.Int(7, request.priority);
    use.Text(8, request.machine_id);
    use.Int(9, request.accepted_unix_ms != 0 ? request.accepted_unix_ms : NowUnixMs());
    st = s.Step(use, "accepting request '" + request.request_id + "'");
    outcome.is_new = st.ok() && sqlite3_changes(s.db) == 1;
  }
  if (st.ok()) {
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
  if (st.ok()) st = s.Transaction(s.commit, "committing request '" + request.request_id + "'");
  if (!st.ok()) {
    s.Transaction(s.rollback, "rolling back");
    return st;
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
  StatementUse use(s.finish);
  use.Text(1, request_id);
  use.Text(2, JobStateName(state));
  use.Int(3, error_code);
  use.Text(4, message);
  use.Text(5, field);
  use.Text(6, result_type);
  use.Blob(7, result);
  use.Int(8, NowUnixMs());
  if (Status st = s.Step(use, "finishing request '" + request_id + "'"); !st.ok()) return st;
  if (sqlite3_changes(s.db) == 0) return s.NotUpdatable(request_id, "finish");
  return Status::Ok();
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
  StatementUse use(s.purge);
  use.Int(1, unix_ms);
  return s.Step(use, "purging finished requests");
}

}  // namespace servotune::server
