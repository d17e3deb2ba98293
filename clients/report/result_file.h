// Loading a result file and its request: which plugin's result it is (from its top-level field
// names, or as told), and the message types of both.
#pragma once

#include <google/protobuf/message.h>

#include <memory>
#include <string>
#include <vector>

#include "servotune/report/report.h"
#include "servotune/sdk/status.h"

namespace servotune::report {

struct ResultKind {
  const char* name;          // "peak_filter"
  const char* result_type;   // "servotune.v1.PeakFilterResult"
  const char* request_type;  // "servotune.v1.PeakFilterRequest"; "" when there is none
  const char* title;         // "Peak filters (M ch. 7)"
};

const std::vector<ResultKind>& Kinds();

struct LoadedResult {
  const ResultKind* kind = nullptr;
  std::unique_ptr<google::protobuf::Message> result;
  std::unique_ptr<google::protobuf::Message> request;  // null without --request
};

StatusOr<LoadedResult> LoadResult(const ReportOptions& options);

// The names of the top-level members of a JSON object, without parsing the values.
StatusOr<std::vector<std::string>> TopLevelKeys(std::string_view json);

}  // namespace servotune::report
