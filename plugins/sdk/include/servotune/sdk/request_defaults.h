// The defaults of a plugin's request. A proto3 number or string the request leaves 0 / empty, a
// repeated field it leaves empty, and a proto3 `optional` field it leaves absent take the plugin's
// default. Each plugin writes its defaults once, in one constexpr table of Default entries
// (plugins/<name>/defaults.h, quoted by the comments of its .proto), and reads every such field
// through OrDefault / CheckedOrDefault, so "0 means the default" means one thing everywhere: 0 is
// never a value of its own, and a value that is given is used as it is once it passes the range
// check.
#pragma once

#include <string>
#include <string_view>
#include <type_traits>

#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"

namespace servotune {

template <typename T>
struct Default {
  std::string_view field;  // the request's field, as an error names it ("gain_margin_db")
  T value;                 // what 0 / empty / absent stands for
};

// A number (or enum) field: d.value when the request left it 0.
template <typename T>
constexpr T OrDefault(T value, const Default<T>& d) {
  return value == T{} ? d.value : value;
}

// A string field: d.value when the request left it empty.
inline std::string OrDefault(const std::string& value, const Default<std::string_view>& d) {
  return value.empty() ? std::string(d.value) : value;
}

// A proto3 `optional` field: d.value when absent (`present` = has_<field>()).
template <typename T>
constexpr T OrDefault(bool present, T value, const Default<T>& d) {
  return present ? value : d.value;
}

// As OrDefault, and a given value must satisfy ok(value), else the error
// InvalidArgument(d.field, "<value> <requirement>"), e.g. "beta: 0.5 is not greater than 1 (7.22)".
template <typename T, typename Ok>
StatusOr<T> CheckedOrDefault(T value, const Default<T>& d, std::string_view requirement, Ok ok) {
  if (value == T{}) return d.value;
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isfinite(value) && ok(value)) return value;
    return InvalidArgument(std::string(d.field), Number(value) + " " + std::string(requirement));
  } else {
    if (ok(value)) return value;
    return InvalidArgument(std::string(d.field),
                           std::to_string(value) + " " + std::string(requirement));
  }
}

}  // namespace servotune
