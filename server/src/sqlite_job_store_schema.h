// The tables of the SQLite job store (schema version 2, sqlite_job_store.h) and the column lists
// its statements share.
#pragma once

namespace servotune::server::sqlite {

// The schema this code reads and writes (sqlite_job_store.h).
inline constexpr int kSchemaVersion = 2;

// A job without a result has no results row. States are stored by name so the file reads well in
// the sqlite3 shell.
inline constexpr const char* kSchema = R"sql(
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

}  // namespace servotune::server::sqlite
