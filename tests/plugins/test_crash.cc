// test_crash: takes its worker process down by a segfault, abort() or exit(code), as requested
// (optionally leaving a forked child behind).
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

#include "servotune/sdk/plugin_support.h"
#include "servotune/v1/test_plugins.pb.h"

namespace servotune::test_plugins {
namespace {

// Read at run time, so the compiler cannot see that the store below is through a null pointer
// (and turn it into a trap instruction, which would raise SIGILL instead of SIGSEGV).
volatile uintptr_t null_address = 0;

Status Crash(const v1::TestCrashRequest& request, v1::TestCrashResult*, const plugin::Context&) {
  // The crash is the point of the test; a core dump would only cost time and disk.
  const rlimit no_core{0, 0};
  setrlimit(RLIMIT_CORE, &no_core);
  switch (request.how()) {
    case v1::TestCrashRequest::FORK_AND_SEGFAULT:
      // The child keeps copies of the worker's pipe ends: the server must not wait for their EOF.
      if (fork() == 0) {
        sleep(30);
        _exit(0);
      }
      [[fallthrough]];
    case v1::TestCrashRequest::SEGFAULT:
      *reinterpret_cast<volatile int*>(null_address) = 1;
      break;
    case v1::TestCrashRequest::ABORT:
      std::abort();
    case v1::TestCrashRequest::EXIT:
      std::exit(request.exit_code());
    default:
      break;
  }
  return InvalidArgument("how", std::to_string(request.how()) + " is not a known way to crash");
}

}  // namespace
}  // namespace servotune::test_plugins

SERVOTUNE_PLUGIN("test_crash", "0.1.0", servotune::v1::TestCrashRequest,
                 servotune::v1::TestCrashResult, servotune::test_plugins::Crash)
