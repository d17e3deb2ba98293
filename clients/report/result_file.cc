#include "result_file.h"

#include <google/protobuf/descriptor.h>

#include <fstream>
#include <sstream>

#include "servotune/formats/message_file.h"
#include "servotune/sdk/json.h"

namespace servotune::report {
namespace {

// Skips a JSON value starting at json[i] (string, object, array, literal); returns the index after.
std::size_t SkipValue(std::string_view json, std::size_t i) {
  if (i >= json.size()) return i;
  if (json[i] == '"') {
    for (++i; i < json.size() && json[i] != '"'; ++i) {
      if (json[i] == '\\') ++i;
    }
    return i + 1;
  }
  if (json[i] == '{' || json[i] == '[') {
    int depth = 0;
    for (; i < json.size(); ++i) {
      const char c = json[i];
      if (c == '"') {
        i = SkipValue(json, i) - 1;
      } else if (c == '{' || c == '[') {
        ++depth;
      } else if (c == '}' || c == ']') {
        if (--depth == 0) return i + 1;
      }
    }
    return i;
  }
  while (i < json.size() && json[i] != ',' && json[i] != '}' && json[i] != ']') ++i;
  return i;
}

std::size_t SkipSpace(std::string_view json, std::size_t i) {
  while (i < json.size() &&
         (json[i] == ' ' || json[i] == '\n' || json[i] == '\r' || json[i] == '\t'))
    ++i;
  return i;
}

bool HasField(const google::protobuf::Descriptor* d, const std::string& key) {
  return d->FindFieldByName(key) != nullptr || d->FindFieldByCamelcaseName(key) != nullptr;
}

StatusOr<std::string> ReadFile(const std::string& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument(field, "cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

StatusOr<const ResultKind*> KindNamed(const std::string& name) {
  for (const ResultKind& k : Kinds()) {
    if (name == k.name) return &k;
  }
  std::string known;
  for (const ResultKind& k : Kinds()) {
    if (!known.empty()) known += ", ";
    known += k.name;
  }
  return InvalidArgument("--plugin", "'" + name + "' has no report; known: " + known);
}

// The one kind whose result message has every top-level field of the file.
StatusOr<const ResultKind*> KindOfJson(std::string_view json, const std::string& path) {
  StatusOr<std::vector<std::string>> keys = TopLevelKeys(json);
  if (!keys.ok()) return keys.status();
  std::vector<const ResultKind*> matches;
  for (const ResultKind& k : Kinds()) {
    const auto* d =
        google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(k.result_type);
    bool all = d != nullptr;
    for (const std::string& key : *keys) all = all && HasField(d, key);
    if (all) matches.push_back(&k);
  }
  if (matches.size() == 1) return matches[0];
  if (matches.empty()) {
    return InvalidArgument("result", "'" + path +
                                         "' is not a result servotune reports on (its "
                                         "fields match no result message); give --plugin");
  }
  return InvalidArgument("result", "'" + path + "': its fields fit several results (" +
                                       std::string(matches[0]->name) + ", " + matches[1]->name +
                                       "); give --plugin");
}

}  // namespace

const std::vector<ResultKind>& Kinds() {
  static const std::vector<ResultKind> kinds = {
      {"analysis", "servotune.v1.AnalysisResult", "servotune.v1.AnalysisRequest",
       "MIMO loop analysis"},
      {"peak_filter", "servotune.v1.PeakFilterResult", "servotune.v1.PeakFilterRequest",
       "Peak filters by the concave-convex procedure (M ch. 7)"},
      {"resonant_filter", "servotune.v1.ResonantFilterResult", "servotune.v1.ResonantFilterRequest",
       "Multiple resonant filters, dual-stage HDD (M ch. 6)"},
      {"mode_shape", "servotune.v1.ModeShapeResult", "servotune.v1.ModeShapeRequest",
       "Mode shapes and directional notch filters (Hoogendijk et al. 2014)"},
      {"ilc", "servotune.v1.IlcResult", "servotune.v1.IlcRequest",
       "ILC update with sampled-data basis functions (M ch. 4-5)"},
      {"ilc_run", "servotune.v1.IlcSimRun", "", "ILC trials (servotune-sim)"},
  };
  return kinds;
}

std::vector<std::string> ReportKinds() {
  std::vector<std::string> names;
  for (const ResultKind& k : Kinds()) names.push_back(k.name);
  return names;
}

StatusOr<std::vector<std::string>> TopLevelKeys(std::string_view json) {
  std::size_t i = SkipSpace(json, 0);
  if (i >= json.size() || json[i] != '{') return InvalidArgument("result", "is not a JSON object");
  std::vector<std::string> keys;
  i = SkipSpace(json, i + 1);
  while (i < json.size() && json[i] != '}') {
    if (json[i] != '"')
      return InvalidArgument("result", "is not valid JSON (a member name expected)");
    const std::size_t end = SkipValue(json, i);
    keys.emplace_back(json.substr(i + 1, end - i - 2));
    i = SkipSpace(json, end);
    if (i >= json.size() || json[i] != ':') return InvalidArgument("result", "is not valid JSON");
    i = SkipSpace(json, SkipValue(json, SkipSpace(json, i + 1)));
    if (i < json.size() && json[i] == ',') i = SkipSpace(json, i + 1);
  }
  return keys;
}

StatusOr<LoadedResult> LoadResult(const ReportOptions& options) {
  LoadedResult loaded;
  const bool binary = formats::IsBinaryProtoPath(options.result_path);
  if (!options.kind.empty()) {
    StatusOr<const ResultKind*> kind = KindNamed(options.kind);
    if (!kind.ok()) return kind.status();
    loaded.kind = *kind;
  } else if (binary) {
    return InvalidArgument("--plugin",
                           "a binary result (.pb) does not say its plugin; give "
                           "--plugin");
  }
  std::string json;
  if (!binary) {
    StatusOr<std::string> text = ReadFile(options.result_path, "result");
    if (!text.ok()) return text.status();
    json = std::move(*text);
    if (loaded.kind == nullptr) {
      StatusOr<const ResultKind*> kind = KindOfJson(json, options.result_path);
      if (!kind.ok()) return kind.status();
      loaded.kind = *kind;
    }
  }
  loaded.result = formats::NewMessage(loaded.kind->result_type);
  if (!loaded.result) return Status(StatusCode::kInternal, "unknown message type");
  Status s = binary ? formats::ReadMessageFile(options.result_path, loaded.result.get())
                    : ParseJson(json, loaded.result.get());
  if (!s.ok()) return s.WithFieldPrefix("result");
  if (!options.request_path.empty()) {
    if (loaded.kind->request_type[0] == '\0') {
      return InvalidArgument(
          "--request", std::string("a ") + loaded.kind->name + " result has no request to read");
    }
    loaded.request = formats::NewMessage(loaded.kind->request_type);
    if (Status r = formats::ReadMessageFile(options.request_path, loaded.request.get()); !r.ok())
      return r.WithFieldPrefix("--request");
  }
  return loaded;
}

}  // namespace servotune::report
