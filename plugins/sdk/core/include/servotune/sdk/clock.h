// The clocks of servotune, in one place: a steady clock for durations and the wall clock as Unix
// epoch milliseconds for what is stored or sent (the job store, the bus; 0 there means "not set").
#pragma once

#include <chrono>
#include <cstdint>

namespace servotune {

using Clock = std::chrono::steady_clock;

// Seconds since `since` (steady clock).
inline double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Milliseconds since `since` (steady clock), for logs of how long a step took.
inline double MillisecondsSince(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Wall-clock time as Unix epoch milliseconds.
inline int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace servotune
