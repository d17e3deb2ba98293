// One page builder per result kind (<kind>_report.cc): the tables and figures of the plugin's
// method, from its result and, where the result does not carry the data, its request. A figure
// that needs the request when there is none is kept with `missing` saying so.
#pragma once

#include "page_model.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/analysis.pb.h"
#include "servotune/v1/ilc.pb.h"
#include "servotune/v1/mode_shape.pb.h"
#include "servotune/v1/peak_filter.pb.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune::report {

// The `missing` text of a figure that needs the request.
inline std::string NeedsRequest(const std::string& what) {
  return "this figure needs " + what +
         ", which the result does not carry: pass the design's "
         "request with --request";
}

Status BuildAnalysisPage(const v1::AnalysisResult& result, const v1::AnalysisRequest* request,
                         Page* page);
Status BuildPeakFilterPage(const v1::PeakFilterResult& result, const v1::PeakFilterRequest* request,
                           Page* page);
Status BuildResonantFilterPage(const v1::ResonantFilterResult& result,
                               const v1::ResonantFilterRequest* request, Page* page);
Status BuildModeShapePage(const v1::ModeShapeResult& result, const v1::ModeShapeRequest* request,
                          Page* page);
Status BuildIlcPage(const v1::IlcResult& result, const v1::IlcRequest* request, Page* page);
Status BuildIlcRunPage(const v1::IlcSimRun& run, Page* page);

}  // namespace servotune::report
