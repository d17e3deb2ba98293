// Writing a plugin in C++: implement
//   servotune::Status Run(const MyRequest&, MyResult*, const servotune::plugin::Context&);
// and export it with SERVOTUNE_PLUGIN("name", "0.1.0", MyRequest, MyResult, Run). The macro builds
// the C descriptor of servotune/plugin.h: it parses the request bytes, turns exceptions into
// INTERNAL errors and serialises the result, so plugin code deals only in typed messages and
// Status.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "servotune/plugin.h"
#include "servotune/sdk/status.h"

namespace servotune::plugin {

// What the host gives a running plugin: a progress sink and a cancellation flag.
class Context {
 public:
  Context(const servotune_progress_sink* progress, const servotune_cancel_token* cancel)
      : progress_(progress), cancel_(cancel) {}
  Context() = default;  // no progress, never cancelled (library use and tests)

  void Report(double progress, int64_t iteration, double objective,
              std::string_view message = {}) const;
  bool cancelled() const;
  // Status to return when cancelled() turned true.
  static Status Cancelled() { return {StatusCode::kCancelled, "cancelled by request"}; }

 private:
  const servotune_progress_sink* progress_ = nullptr;
  const servotune_cancel_token* cancel_ = nullptr;
};

namespace internal {
void Fill(servotune_run_output* out, const Status& status);
void FillResult(servotune_run_output* out, const std::string& bytes);
void ReleaseOutput(servotune_run_output* out);
Status CurrentExceptionStatus();

template <typename Request, typename Result, Status (*Fn)(const Request&, Result*, const Context&)>
void TypedRun(const uint8_t* request, size_t size, const servotune_progress_sink* progress,
              const servotune_cancel_token* cancel, servotune_run_output* out) {
  Status status;
  std::string bytes;
  try {
    Request req;
    if (size > static_cast<size_t>(INT32_MAX) ||
        !req.ParseFromArray(request, static_cast<int>(size))) {
      Fill(out, InvalidArgument("payload", "not a valid serialized " +
                                               std::string(Request::descriptor()->full_name())));
      return;
    }
    Result result;
    status = Fn(req, &result, Context(progress, cancel));
    if (status.ok()) result.SerializeToString(&bytes);
  } catch (...) {
    status = CurrentExceptionStatus();
  }
  if (status.ok()) {
    FillResult(out, bytes);
  } else {
    Fill(out, status);
  }
}
}  // namespace internal

}  // namespace servotune::plugin

#define SERVOTUNE_PLUGIN(NAME, VERSION, REQUEST, RESULT, FN)                           \
  extern "C" __attribute__((visibility("default"))) const servotune_plugin_descriptor* \
  servotune_plugin_v1(void) {                                                          \
    static const std::string request_type(REQUEST::descriptor()->full_name());         \
    static const std::string result_type(RESULT::descriptor()->full_name());           \
    static const servotune_plugin_descriptor descriptor{                               \
        SERVOTUNE_PLUGIN_API_VERSION,                                                  \
        NAME,                                                                          \
        VERSION,                                                                       \
        request_type.c_str(),                                                          \
        result_type.c_str(),                                                           \
        &::servotune::plugin::internal::TypedRun<REQUEST, RESULT, FN>,                 \
        &::servotune::plugin::internal::ReleaseOutput};                                \
    return &descriptor;                                                                \
  }
