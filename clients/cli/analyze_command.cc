// `servotune analyze --plant P --controller C [--rga-hz f1,f2] [--decouple-hz f] [--out res.json]`:
// builds an AnalysisRequest from two FRF files (any format of clients/formats/frf_file.h: JSON, pb,
// CSV, UFF58, .mat with --var / --freq-unit), runs the `analysis` plugin in-process and prints its
// outcome's report; --out writes the full result as JSON.
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "servotune/formats/frf_file.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/plugin_loader.h"
#include "servotune/v1/analysis.pb.h"

namespace servotune::cli {
namespace {

// An FRF file in any format the CLI reads (clients/formats/frf_file.h).
Status ReadFrfFile(const std::string& path, const std::string& field,
                   const formats::FrfReadOptions& options, v1::FrequencyResponse* out) {
  auto frf = formats::ReadFrfFile(path, options);
  if (!frf.ok()) return frf.status().WithFieldPrefix(field);
  frf::ToProto(*frf, out);
  return {};
}

StatusOr<std::vector<double>> ParseList(const std::string& text, const std::string& field) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == nullptr || *end != '\0') {
      return InvalidArgument(field, "'" + item + "' is not a number");
    }
    values.push_back(v);
  }
  return values;
}

}  // namespace

int RunAnalyze(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2,
                             {"plant", "controller", "rga-hz", "decouple-hz", "circle-radius",
                              "out", "plugin-dir", "var", "freq-unit"},
                             {"no-spectra"});
  if (!cl.ok()) return Fail(cl.status());
  if (!cl->positional.empty()) {
    return Fail(InvalidArgument(cl->positional[0], "unexpected argument"));
  }
  if (!cl->Has("plant")) return Fail(InvalidArgument("--plant", "a plant FRF file is needed"));
  if (!cl->Has("controller")) {
    return Fail(InvalidArgument("--controller", "a controller FRF file is needed"));
  }
  v1::AnalysisRequest request;
  formats::FrfReadOptions read;
  read.mat.variable = cl->Value("var");
  read.mat.frequency_unit = cl->Value("freq-unit");
  if (Status s = ReadFrfFile(cl->Value("plant"), "plant", read, request.mutable_plant()); !s.ok()) {
    return Fail(s);
  }
  if (Status s =
          ReadFrfFile(cl->Value("controller"), "controller", read, request.mutable_controller());
      !s.ok()) {
    return Fail(s);
  }
  if (cl->Has("rga-hz")) {
    auto list = ParseList(cl->Value("rga-hz"), "--rga-hz");
    if (!list.ok()) return Fail(list.status());
    for (double f : *list) request.add_rga_frequencies_hz(f);
  }
  for (const auto& [flag, setter] :
       std::initializer_list<std::pair<const char*, void (v1::AnalysisRequest::*)(double)>>{
           {"decouple-hz", &v1::AnalysisRequest::set_decoupling_frequency_hz},
           {"circle-radius", &v1::AnalysisRequest::set_circle_radius}}) {
    if (!cl->Has(flag)) continue;
    auto v = ParseList(cl->Value(flag), std::string("--") + flag);
    if (!v.ok()) return Fail(v.status());
    if (v->size() != 1) return Fail(InvalidArgument(std::string("--") + flag, "one number"));
    (request.*setter)((*v)[0]);
  }
  request.set_omit_spectra(cl->Has("no-spectra"));

  const std::string dir = cl->Value("plugin-dir", plugin::DefaultPluginDirectory());
  plugin::PluginSet plugins = plugin::LoadPluginDirectory(dir);
  const plugin::LoadedPlugin* analysis = plugins.Find("analysis");
  if (analysis == nullptr) {
    return Fail(NotFound("plugin", "no plugin 'analysis' in " + dir));
  }
  plugin::RunOutcome outcome = analysis->Run(request.SerializeAsString());
  if (!outcome.status.ok()) return Fail(outcome.status);
  v1::AnalysisResult result;
  if (!result.ParseFromString(outcome.result)) {
    return Fail({StatusCode::kInternal, "the analysis plugin returned an unreadable result"});
  }
  std::cout << result.outcome().report();
  if (cl->Has("out")) {
    if (Status s = WriteJsonFile(cl->Value("out"), result); !s.ok()) {
      return Fail(s.WithFieldPrefix("--out"));
    }
  }
  if (Status s = DesignVerdict(result.outcome()); !s.ok()) return Fail(s);
  return 0;
}

}  // namespace servotune::cli
