// The one result contract (common.proto DesignOutcome, DESIGN.md §1): every plugin's result message
// carries `DesignOutcome outcome = 100` -- feasible, explanation (what failed, what to relax), the
// report a person reads, the main solver's summary (solver_summary_proto.h) and headline metrics
// before/after -- and clients judge a design from it alone.
//
// Plugins fill it (AddMetric for the metrics); clients that hold only a result's bytes and its type
// name read it with ReadOutcome, without parsing or reflecting over the rest.
#pragma once

#include <limits>
#include <optional>
#include <string_view>

#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune {

// The field number of `outcome` in every result message.
inline constexpr int kOutcomeFieldNumber = 100;

// Metric.before of a figure that has no "before" (an analysis: nothing was designed).
inline constexpr double kNoBefore = std::numeric_limits<double>::quiet_NaN();

// Appends one headline figure: `name` (snake_case), its `unit` ("" for a ratio), the values
// before and after the design, which direction is better, and what it is of (`scope`: an axis, a
// case, a loop; "" for the whole design).
void AddMetric(v1::DesignOutcome* outcome, std::string_view name, std::string_view unit,
               double before, double after, v1::Metric::Better better, std::string_view scope = {});

// The DesignOutcome of a serialized result message (field 100, common.proto), the other fields
// skipped unread. nullopt when the result carries none (only the test plugins' echo can); an error
// when the bytes are not a protobuf message.
StatusOr<std::optional<v1::DesignOutcome>> ReadOutcome(std::string_view result_bytes);

}  // namespace servotune
