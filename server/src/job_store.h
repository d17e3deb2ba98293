// The job store (DESIGN.md §6): every accepted request and its outcome, in SQLite (WAL mode).
// A request is written before it is acknowledged; a result is written before it is published. After
// a crash the server resumes every request that is accepted or running, and publishes every
// finished result not yet marked published.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::server {

enum class JobState { kAccepted, kRunning, kDone, kFailed, kCancelled, kRejected };
const char* JobStateName(JobState s);  // "accepted", "running", ...

struct JobRecord {
  // From the request.
  std::string request_id;
  std::string client_id;
  std::string plugin;
  std::string payload_type;
  std::string payload;           // protobuf bytes
  int64_t deadline_unix_ms = 0;  // 0 = none
  int32_t priority = 0;
  std::string machine_id;
  // Outcome.
  JobState state = JobState::kAccepted;
  int32_t error_code = 0;  // servotune.v1.Status.Code when failed/rejected/cancelled
  std::string message;
  std::string field;
  std::string result_type;
  std::string result;      // protobuf bytes when done
  bool published = false;  // result (or final status) published on the bus
  int32_t attempts = 0;    // times it was started (a resume after a crash adds one)
  int64_t accepted_unix_ms = 0;
  int64_t finished_unix_ms = 0;
};

struct JobStoreOptions {
  // The store always runs in WAL mode with a 5 s busy timeout.
  // FULL: fsync on every commit (survives power loss). NORMAL: WAL without fsync per commit
  // (survives a process crash or kill -9, which is what the server guarantees by default, but a
  // power loss or kernel panic may lose the last commits).
  bool synchronous_full = false;
};

class JobStore {
 public:
  static StatusOr<std::unique_ptr<JobStore>> Open(const std::string& path,
                                                  const JobStoreOptions& options = {});
  ~JobStore();

  // Inserts `request` as accepted if its request_id is new. Returns the stored record and whether
  // it was new (a duplicate returns the first request's record, whatever its state).
  struct AcceptOutcome {
    bool is_new = false;
    JobRecord record;
  };
  // `request` is taken by value so a caller that moves it in (the dispatcher) does not copy the
  // payload again: a new record is moved into the outcome.
  StatusOr<AcceptOutcome> Accept(JobRecord request);

  Status MarkRunning(const std::string& request_id);  // attempts += 1
  // Final state with its error (if any) and result bytes (if done); published = false. Only an
  // accepted or running request can be finished (or marked running): a second Finish of a final
  // request is refused (kInvalidArgument, "... already done") and the first outcome is kept, so a
  // request never completes twice. Unknown id: kNotFound.
  Status Finish(const std::string& request_id, JobState state, int32_t error_code,
                const std::string& message, const std::string& field,
                const std::string& result_type, const std::string& result);
  Status MarkPublished(const std::string& request_id);

  StatusOr<std::optional<JobRecord>> Get(const std::string& request_id) const;
  // Accepted or running, oldest first: what to resume after a restart.
  StatusOr<std::vector<JobRecord>> Unfinished() const;
  // Finished but not yet published: what to publish after a restart.
  StatusOr<std::vector<JobRecord>> Unpublished() const;
  // Counts per state, for ServerStatus.
  StatusOr<std::vector<std::pair<JobState, int64_t>>> CountByState() const;
  // Deletes finished and published jobs that finished before the given time (result retention).
  // Unpublished results are kept until they are published.
  Status PurgeFinishedBefore(int64_t unix_ms);

 private:
  JobStore() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace servotune::server
