/* The plugin ABI (DESIGN.md §1, issue 3). A plugin is a shared library that exports one C entry
 * point, servotune_plugin_v1(), returning its descriptor. Everything that crosses the boundary is
 * plain C: request and result are protobuf bytes, errors are a code (servotune.v1.Status.Code), a
 * message and a field path. Nothing is thrown across it. */
#ifndef SERVOTUNE_PLUGIN_H_
#define SERVOTUNE_PLUGIN_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SERVOTUNE_PLUGIN_API_VERSION 1u
#define SERVOTUNE_PLUGIN_ENTRY_POINT "servotune_plugin_v1"

/* The codes of servotune_run_output.code: the numbers of servotune.v1.Status.Code (common.proto)
 * and of servotune::StatusCode (servotune/sdk/status.h); static_asserts in the sdk tie the three.
 */
enum servotune_status_code {
  SERVOTUNE_STATUS_OK = 0,
  SERVOTUNE_STATUS_INVALID_ARGUMENT = 1,
  SERVOTUNE_STATUS_INFEASIBLE = 2,
  SERVOTUNE_STATUS_FAILED = 3,
  SERVOTUNE_STATUS_CANCELLED = 4,
  SERVOTUNE_STATUS_DEADLINE_EXCEEDED = 5,
  SERVOTUNE_STATUS_UNAVAILABLE = 6,
  SERVOTUNE_STATUS_INTERNAL = 7,
  SERVOTUNE_STATUS_NOT_FOUND = 8
};

/* Called by the plugin during long work, at least once a second. progress in [0, 1] (or < 0 when
 * unknown). The host copies message before returning. */
typedef struct servotune_progress_sink {
  void* context;
  void (*report)(void* context, double progress, int64_t iteration, double objective,
                 const char* message);
} servotune_progress_sink;

/* Polled by the plugin between iterations; non-zero means stop and return
 * SERVOTUNE_STATUS_CANCELLED. */
typedef struct servotune_cancel_token {
  void* context;
  int (*is_cancelled)(void* context);
} servotune_cancel_token;

/* Filled by run(). On success code = SERVOTUNE_STATUS_OK and result/result_size hold the
 * serialized result message. On failure code is another servotune_status_code and message/field
 * say why. All buffers are allocated by the plugin and
 * released by the host through the descriptor's release_output(). */
typedef struct servotune_run_output {
  int32_t code;
  uint8_t* result;
  size_t result_size;
  char* message;
  char* field;
} servotune_run_output;

typedef struct servotune_plugin_descriptor {
  uint32_t api_version;     /* SERVOTUNE_PLUGIN_API_VERSION the plugin was built against */
  const char* name;         /* e.g. "peak_filter" */
  const char* version;      /* the plugin's own version, e.g. "0.1.0" */
  const char* request_type; /* full protobuf name, e.g. "servotune.v1.PeakFilterRequest" */
  const char* result_type;  /* e.g. "servotune.v1.PeakFilterResult" */
  void (*run)(const uint8_t* request, size_t request_size, const servotune_progress_sink* progress,
              const servotune_cancel_token* cancel, servotune_run_output* output);
  void (*release_output)(servotune_run_output* output);
} servotune_plugin_descriptor;

typedef const servotune_plugin_descriptor* (*servotune_plugin_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* SERVOTUNE_PLUGIN_H_ */
