// `servotune report RESULT.json [--request REQ.json] --out report.html [--png DIR] [--plugin P]`
// and `servotune report --fleet DIR --out index.html`: self-contained HTML pages (issue 17,
// clients/report).
#include <iostream>

#include "commands.h"
#include "servotune/report/report.h"

namespace servotune::cli {

int RunReport(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"request", "out", "png", "plugin", "fleet"}, {});
  if (!cl.ok()) return Fail(cl.status());
  if (!cl->Has("out")) return Fail(InvalidArgument("--out", "the page to write is needed"));
  const std::string out = cl->Value("out");
  if (cl->Has("fleet")) {
    if (!cl->positional.empty()) {
      return Fail(InvalidArgument(cl->positional[0], "a fleet page takes no result file"));
    }
    std::vector<std::string> written;
    if (Status s = report::WriteFleetReport(cl->Value("fleet"), out, &written); !s.ok()) {
      return Fail(s);
    }
    for (const std::string& path : written) std::cout << "wrote " << path << "\n";
    return 0;
  }
  if (cl->positional.size() != 1) {
    return Fail(InvalidArgument("result", "name one result file (or --fleet DIR)"));
  }
  report::ReportOptions options;
  options.result_path = cl->positional[0];
  options.request_path = cl->Value("request");
  options.kind = cl->Value("plugin");
  if (Status s = report::WriteReport(options, out); !s.ok()) return Fail(s);
  std::cout << "wrote " << out << "\n";
  if (cl->Has("png")) {
    auto pngs = report::WritePngs(out, cl->Value("png"));
    if (!pngs.ok()) return Fail(pngs.status());
    for (const std::string& path : *pngs) std::cout << "wrote " << path << "\n";
  }
  return 0;
}

}  // namespace servotune::cli
