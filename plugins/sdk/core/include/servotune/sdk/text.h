// Small text helpers for the reports that solvers and plugins write (FullReport, result `report`).
#pragma once

#include <cstdio>
#include <string>

#include "servotune/sdk/clock.h"  // Clock and Seconds, which the reports' timings use

namespace servotune {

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
