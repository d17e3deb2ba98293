// `servotune report`: self-contained HTML pages of design results (issue 17).
//
// One result (and optionally its request, which supplies what the result does not carry: the
// plant and controller FRFs of a peak-filter design, the plant cases of a resonant one) becomes
// one HTML file that opens offline: the outcome and margins tables, then the plugin's figures,
// interactive (zoom, pan, hover read-out, log axes) through the inlined plotly.js. A figure whose
// data is absent says so and why. A fleet directory (index.json, see FleetIndex in
// idl/proto/servotune/v1/fleet_index.proto) becomes an index page linking one page per machine.
#pragma once

#include <string>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::report {

// The kinds of result with a page: "analysis", "peak_filter", "resonant_filter", "mode_shape",
// "ilc" (one update, IlcResult) and "ilc_run" (servotune-sim's trials, IlcSimRun).
std::vector<std::string> ReportKinds();

struct ReportOptions {
  std::string result_path;   // protobuf JSON (or .pb, then `kind` is needed)
  std::string request_path;  // optional: the request, JSON or .pb
  std::string kind;          // empty: told by the result's fields
};

// The page as HTML text.
StatusOr<std::string> ReportHtml(const ReportOptions& options);
Status WriteReport(const ReportOptions& options, const std::string& out_path);

// The fleet page of the directory `dir` (its index.json) to out_path, and one page per machine
// with a result beside it (<dir of out_path>/<machine>.html). `written` gets every file written.
Status WriteFleetReport(const std::string& dir, const std::string& out_path,
                        std::vector<std::string>* written);

struct PngOptions {
  std::string chromium;  // empty: $SERVOTUNE_CHROMIUM, else /usr/bin/chromium
  int width = 1000;      // [px]
  int height = 560;
  double timeout_s = 120;
};

// Opens the page in headless Chromium and writes each drawn figure as <dir>/<figure id>.png.
StatusOr<std::vector<std::string>> WritePngs(const std::string& html_path, const std::string& dir,
                                             const PngOptions& options = {});

}  // namespace servotune::report
