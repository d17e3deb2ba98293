// The design's verdict for the top of every page, from the result's DesignOutcome (field 100 of
// every result message, common.proto), read from the result's bytes as every client reads it
// (servotune/sdk/design_outcome.h: ReadOutcome), so any result message works without looking its
// fields up by name: clients judge a design by that message alone (DESIGN.md §1).
#pragma once

#include <google/protobuf/message.h>

#include <optional>

#include "page_model.h"
#include "servotune/v1/common.pb.h"

namespace servotune::report {

// The result's outcome, or nullopt when it has none.
std::optional<v1::DesignOutcome> FindOutcome(const google::protobuf::Message& result);

OutcomeView ViewOutcome(const google::protobuf::Message& result);

// "native, converged, 42 iterations, 0.12 s".
std::string SolverLine(const v1::SolverSummary& solver);

}  // namespace servotune::report
