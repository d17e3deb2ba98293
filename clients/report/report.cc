// One result -> one page (report.h): load, build the kind's page, write HTML.
#include "servotune/report/report.h"

#include <fstream>

#include "builders.h"
#include "outcome.h"
#include "page_html.h"
#include "result_file.h"

namespace servotune::report {
namespace {

template <typename T>
const T& As(const google::protobuf::Message& m) {
  return static_cast<const T&>(m);
}
template <typename T>
const T* AsOptional(const std::unique_ptr<google::protobuf::Message>& m) {
  return m ? static_cast<const T*>(m.get()) : nullptr;
}

Status BuildPage(const LoadedResult& loaded, Page* page) {
  const std::string kind = loaded.kind->name;
  const google::protobuf::Message& r = *loaded.result;
  if (kind == "analysis") {
    return BuildAnalysisPage(As<v1::AnalysisResult>(r),
                             AsOptional<v1::AnalysisRequest>(loaded.request), page);
  }
  if (kind == "peak_filter") {
    return BuildPeakFilterPage(As<v1::PeakFilterResult>(r),
                               AsOptional<v1::PeakFilterRequest>(loaded.request), page);
  }
  if (kind == "resonant_filter") {
    return BuildResonantFilterPage(As<v1::ResonantFilterResult>(r),
                                   AsOptional<v1::ResonantFilterRequest>(loaded.request), page);
  }
  if (kind == "mode_shape") {
    return BuildModeShapePage(As<v1::ModeShapeResult>(r),
                              AsOptional<v1::ModeShapeRequest>(loaded.request), page);
  }
  if (kind == "ilc") {
    return BuildIlcPage(As<v1::IlcResult>(r), AsOptional<v1::IlcRequest>(loaded.request), page);
  }
  if (kind == "ilc_run") return BuildIlcRunPage(As<v1::IlcSimRun>(r), page);
  return Status(StatusCode::kInternal, "no page for " + kind);
}

}  // namespace

StatusOr<std::string> ReportHtml(const ReportOptions& options) {
  StatusOr<LoadedResult> loaded = LoadResult(options);
  if (!loaded.ok()) return loaded.status();
  Page page;
  page.outcome = ViewOutcome(*loaded->result);
  if (Status s = BuildPage(*loaded, &page); !s.ok()) return s;
  page.subtitle = std::string(loaded->kind->title) + " | result " + options.result_path +
                  (options.request_path.empty() ? ", no request (figures that need it say so)"
                                                : ", request " + options.request_path);
  return PageHtml(page);
}

Status WriteReport(const ReportOptions& options, const std::string& out_path) {
  StatusOr<std::string> html = ReportHtml(options);
  if (!html.ok()) return html.status();
  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  if (!out || !(out << *html) || !out.flush()) {
    return InvalidArgument("--out", "cannot write '" + out_path + "'");
  }
  return Status::Ok();
}

}  // namespace servotune::report
