// A plugin library whose descriptor claims plugin API version 999: every host must refuse it, with
// the reason in its log. Written against the C ABI by hand (SERVOTUNE_PLUGIN always stamps the
// current version).
#include "servotune/plugin.h"

namespace {

void Run(const uint8_t*, size_t, const servotune_progress_sink*, const servotune_cancel_token*,
         servotune_run_output* output) {
  *output = servotune_run_output{};
}

void Release(servotune_run_output*) {}

}  // namespace

extern "C" __attribute__((visibility("default"))) const servotune_plugin_descriptor*
servotune_plugin_v1(void) {
  static const servotune_plugin_descriptor descriptor{999u,
                                                      "test_wrong_api",
                                                      "0.1.0",
                                                      "servotune.v1.TestNoopPayload",
                                                      "servotune.v1.TestNoopPayload",
                                                      &Run,
                                                      &Release};
  return &descriptor;
}
