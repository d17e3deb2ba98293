// Small text helpers for the reports that solvers and plugins write (FullReport, result `report`).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace servotune {

using Clock = std::chrono::steady_clock;

// Wall-clock seconds since `since`.
inline double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// printf into a std::string of whatever length the line needs.
template <typename... Args>
std::string Format(const char* format, Args... args) {
  const int n = std::snprintf(nullptr, 0, format, args...);
  if (n <= 0) return {};
  std::string text(static_cast<size_t>(n), '\0');
  std::snprintf(text.data(), text.size() + 1, format, args...);
  return text;
}

}  // namespace servotune
