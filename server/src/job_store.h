// The job store (DESIGN.md §6): every accepted request and its outcome. One interface, one backend
// per database: SQLite (sqlite_job_store.h) is the embedded default for one server; PostgreSQL
// (for several servers sharing a domain) implements the same interface.
//
// What the server relies on, whatever the backend:
// - a request is stored (Accept) before it is acknowledged, and its outcome (Finish) before it is
//   published; MarkPublished follows the publication;
// - Accept is idempotent by request_id: a duplicate gets the first request's record;
// - a request completes at most once: Finish of a request that is already final is refused and
//   the first outcome kept;
// - after a crash, Unfinished() lists what to resume and Unpublished() what to publish again.
// Every call is atomic and may be made from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "servotune/bus/design_state.h"
#include "servotune/sdk/status.h"

namespace servotune::server {

using bus::DesignState;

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
  DesignState state = DesignState::kAccepted;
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

// How a request ended, for JobStore::Finish. The strings are views of the caller's bytes (a result
// may be tens of MB), read during the call.
struct JobOutcome {
  DesignState state = DesignState::kDone;  // a final state: done, failed, cancelled (or rejected)
  Status error;                            // why, when not done (code, field, message)
  std::string_view result_type;            // when done: the result message's full name
  std::string_view result;                 // when done: its bytes

  static JobOutcome Done(std::string_view result_type, std::string_view result) {
    return {DesignState::kDone, Status::Ok(), result_type, result};
  }
  // Failed or cancelled (any state but done), and why.
  static JobOutcome Ended(DesignState state, Status error) {
    return {state, std::move(error), {}, {}};
  }
};

class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts `request` as accepted if its request_id is new. Returns the stored record and whether
  // it was new (a duplicate returns the first request's record, whatever its state). `request` is
  // taken by value so a caller that moves it in does not copy the payload again.
  struct AcceptOutcome {
    bool is_new = false;
    JobRecord record;
  };
  virtual StatusOr<AcceptOutcome> Accept(JobRecord request) = 0;

  // Accepted or running -> running, attempts += 1.
  virtual Status MarkRunning(const std::string& request_id) = 0;
  // The final state with its error (if any) and result (if done); published = false. Only an
  // accepted or running request can be finished (or marked running): a request already final is
  // refused (kInvalidArgument, "... already done") and its first outcome kept. Unknown id:
  // kNotFound.
  virtual Status Finish(const std::string& request_id, const JobOutcome& outcome) = 0;
  virtual Status MarkPublished(const std::string& request_id) = 0;

  virtual StatusOr<std::optional<JobRecord>> Get(const std::string& request_id) const = 0;
  // Accepted or running, oldest first: what to resume after a restart.
  virtual StatusOr<std::vector<JobRecord>> Unfinished() const = 0;
  // Finished but not yet published: what to publish after a restart.
  virtual StatusOr<std::vector<JobRecord>> Unpublished() const = 0;
  // Counts per state, for ServerStatus.
  virtual StatusOr<std::vector<std::pair<DesignState, int64_t>>> CountByState() const = 0;
  // Deletes finished and published jobs that finished before the given time (result retention).
  // Unpublished results are kept until they are published.
  virtual Status PurgeFinishedBefore(int64_t unix_ms) = 0;
};

}  // namespace servotune::server
