// test_noop: returns its request unchanged (round trips and the pool's overhead benchmark).
#include <unistd.h>

#include <cstdio>

#include "servotune/sdk/plugin_support.h"
#include "servotune/v1/test_plugins.pb.h"

namespace servotune::test_plugins {
namespace {

Status Noop(const v1::TestNoopPayload& request, v1::TestNoopPayload* result,
            const plugin::Context&) {
  if (request.print_to_stdout()) {
    // A plugin that prints (a stray debug line) or reads stdin must not reach the worker's pipes.
    std::printf("test_noop: %zu bytes\n", request.data().size());
    std::fflush(stdout);
    char c;
    [[maybe_unused]] ssize_t n = read(STDIN_FILENO, &c, 1);
  }
  *result = request;
  return Status::Ok();
}

}  // namespace
}  // namespace servotune::test_plugins

SERVOTUNE_PLUGIN("test_noop", "0.1.0", servotune::v1::TestNoopPayload,
                 servotune::v1::TestNoopPayload, servotune::test_plugins::Noop)
