// Small text helpers for the reports and messages that solvers and plugins write (FullReport, a
// result's report, an error naming a value). The one copy of each: look here before writing a
// Printf, Fmt, Num or Index of your own.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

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

// Appends the shortest text of x that reads back to the same double (std::to_chars: "12.5",
// "1e-07"), with NaN and infinities spelled as in the protobuf JSON mapping ("NaN", "Infinity",
// "-Infinity").
inline void AppendNumber(double x, std::string* out) {
  if (std::isnan(x)) {
    *out += "NaN";
  } else if (std::isinf(x)) {
    *out += x > 0 ? "Infinity" : "-Infinity";
  } else {
    char buffer[32];
    auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), x);
    out->append(buffer, end);
  }
}

// A value as a message quotes it: "plant.freq_hz[17]: " + Number(12.5) + " is not greater ...".
inline std::string Number(double x) {
  std::string text;
  AppendNumber(x, &text);
  return text;
}

// "field[i]", the path of an element of a repeated field.
inline std::string Indexed(std::string_view field, int i) {
  std::string path(field);
  path += '[';
  path += std::to_string(i);
  path += ']';
  return path;
}

}  // namespace servotune
