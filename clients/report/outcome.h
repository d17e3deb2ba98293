// The design's verdict for the top of every page, from the result's DesignOutcome (field 100,
// common.proto), found by reflection so any result message works: clients judge a design by that
// message alone (DESIGN.md §1).
#pragma once

#include <google/protobuf/message.h>

#include "page_model.h"
#include "servotune/v1/common.pb.h"

namespace servotune::report {

// The result's outcome, or null when it has none (a result from before the field existed).
const v1::DesignOutcome* FindOutcome(const google::protobuf::Message& result);

OutcomeView ViewOutcome(const google::protobuf::Message& result);

// "native, converged, 42 iterations, 0.12 s".
std::string SolverLine(const v1::SolverSummary& solver);

}  // namespace servotune::report
