#include "servotune/sdk/design_outcome.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/wire_format_lite.h>

#include <climits>
#include <string>

namespace servotune {

void AddMetric(v1::DesignOutcome* outcome, std::string_view name, std::string_view unit,
               double before, double after, v1::Metric::Better better, std::string_view scope) {
  v1::Metric* metric = outcome->add_metrics();
  metric->set_name(std::string(name));
  metric->set_unit(std::string(unit));
  metric->set_before(before);
  metric->set_after(after);
  metric->set_better(better);
  metric->set_scope(std::string(scope));
}

StatusOr<std::optional<v1::DesignOutcome>> ReadOutcome(std::string_view bytes) {
  using google::protobuf::internal::WireFormatLite;
  if (bytes.size() > static_cast<size_t>(INT_MAX)) {
    return Status(StatusCode::kInternal, "the result is larger than 2 GiB");
  }
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  const Status unreadable(StatusCode::kInternal, "the result is not a valid protobuf message");
  std::optional<v1::DesignOutcome> outcome;
  while (!in.ExpectAtEnd()) {
    const uint32_t tag = in.ReadTag();
    if (tag == 0) return unreadable;  // a malformed tag (field number 0 is none)
    if (WireFormatLite::GetTagFieldNumber(tag) != kOutcomeFieldNumber ||
        WireFormatLite::GetTagWireType(tag) != WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      if (!WireFormatLite::SkipField(&in, tag)) return unreadable;
      continue;
    }
    uint32_t length = 0;
    std::string field;
    if (!in.ReadVarint32(&length) || !in.ReadString(&field, static_cast<int>(length))) {
      return unreadable;
    }
    if (!outcome) outcome.emplace();
    if (!outcome->MergeFromString(field)) return unreadable;  // repeated occurrences merge
  }
  return outcome;
}

}  // namespace servotune
