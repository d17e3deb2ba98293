// A Page as one self-contained HTML file: tables as HTML, figures as data for the page's script
// (page/report.js), which draws them with the inlined plotting library. Series arrays go in as
// base64 of little-endian float64, each distinct array once (a frequency grid shared by nine cases
// is stored one time).
#pragma once

#include <string>
#include <string_view>

#include "page_model.h"

namespace servotune::report {

std::string PageHtml(const Page& page);

// Text for HTML element content and attribute values.
std::string EscapeHtml(std::string_view text);

// The embedded assets (report_assets.S.in).
std::string_view PlotlyJs();
std::string_view PageJs();
std::string_view PageCss();

}  // namespace servotune::report
