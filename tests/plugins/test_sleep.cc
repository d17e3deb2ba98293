// test_sleep: sleeps for duration_ms, reporting progress every progress_interval_ms and returning
// CANCELLED at the first report after a cancel (unless ignore_cancel).
#include <chrono>
#include <thread>

#include "servotune/sdk/plugin_support.h"
#include "servotune/v1/test_plugins.pb.h"

namespace servotune::test_plugins {
namespace {

using Clock = std::chrono::steady_clock;

Status Sleep(const v1::TestSleepRequest& request, v1::TestSleepResult* result,
             const plugin::Context& context) {
  const auto start = Clock::now();
  const auto duration = std::chrono::milliseconds(request.duration_ms());
  const auto interval = std::chrono::milliseconds(
      request.progress_interval_ms() > 0 ? request.progress_interval_ms() : 100);
  uint32_t reports = 0;
  for (;;) {
    const auto elapsed = Clock::now() - start;
    if (elapsed >= duration) break;
    if (context.cancelled() && !request.ignore_cancel()) return plugin::Context::Cancelled();
    const double fraction = std::chrono::duration<double>(elapsed) / duration;
    context.Report(fraction, reports, 1.0 - fraction, "sleeping");
    ++reports;
    std::this_thread::sleep_for(std::min<Clock::duration>(interval, duration - elapsed));
  }
  result->set_slept_ms(static_cast<uint32_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start).count()));
  result->set_reports(reports);
  result->mutable_outcome()->set_feasible(true);
  result->mutable_outcome()->set_report("test_sleep: slept " + std::to_string(result->slept_ms()) +
                                        " ms, " + std::to_string(reports) + " progress reports\n");
  return Status::Ok();
}

}  // namespace
}  // namespace servotune::test_plugins

SERVOTUNE_PLUGIN("test_sleep", "0.1.0", servotune::v1::TestSleepRequest,
                 servotune::v1::TestSleepResult, servotune::test_plugins::Sleep)
