// A small JSON writer for the page's data (strings escaped so the text can sit inside a <script>
// element), and base64 for the float64 arrays.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace servotune::report {

// A JSON string literal of text: quotes, backslashes, control characters, '<', '>' and '&'
// escaped (so "</script>" cannot end the element), UTF-8 kept.
std::string JsonString(std::string_view text);
// A finite double as the shortest text that reads back to it; non-finite values as null.
std::string JsonNumber(double x);
// Base64 (RFC 4648, with padding) of the little-endian bytes of the doubles.
std::string Float64Base64(const std::vector<double>& values);

}  // namespace servotune::report
