// The job store in SQLite (WAL mode): the embedded default for one server (DESIGN.md §6).
//
// Schema version 2: a jobs row holds only the small columns; the payload and result bytes live in
// tables of their own so MarkRunning, Finish's state change and MarkPublished never touch a blob.
// Version 1 (blobs inside the jobs rows) is refused with a message rather than migrated, and so is
// a store written by a newer server.
#pragma once

#include <memory>
#include <string>

#include "job_store.h"

namespace servotune::server {

struct SqliteJobStoreOptions {
  // The store always runs in WAL mode with a 5 s busy timeout.
  // FULL: fsync on every commit (survives power loss). NORMAL: WAL without fsync per commit
  // (survives a process crash or kill -9, which is what the server guarantees by default, but a
  // power loss or kernel panic may lose the last commits).
  bool synchronous_full = false;
};

// Opens the store at `path`, creating it (and its schema) when the file does not exist.
StatusOr<std::unique_ptr<JobStore>> OpenSqliteJobStore(const std::string& path,
                                                       const SqliteJobStoreOptions& options = {});

}  // namespace servotune::server
