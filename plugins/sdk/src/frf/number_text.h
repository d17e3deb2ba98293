// Doubles as text, for error messages and CSV: the shortest form that reads back to the same
// double (std::to_chars), with NaN / Infinity spelled as in the protobuf JSON mapping.
#pragma once

#include <charconv>
#include <cmath>
#include <string>

namespace servotune::frf::internal {

// Appends the shortest round-trip text of x to *out.
inline void AppendDouble(double x, std::string* out) {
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

inline std::string DoubleText(double x) {
  std::string s;
  AppendDouble(x, &s);
  return s;
}

}  // namespace servotune::frf::internal
