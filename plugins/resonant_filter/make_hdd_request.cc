// make_hdd_request: writes a resonant_filter request (protobuf JSON) from the dual-stage HDD
// benchmark data.
//
//   make_hdd_request --data shared/data/hdd_benchmark --out req.json [--cases 1,2,3] [--stride 10]
//                    [--omit-spectra]
//
// The full request (9 cases x 25 101 points) is ~40 MB of JSON, so it is generated, not committed.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hdd_benchmark.h"
#include "servotune/sdk/json.h"

namespace {

int Usage() {
  std::fprintf(stderr,
               "usage: make_hdd_request --data DIR --out FILE [--cases 1,2,...] [--stride N] "
               "[--omit-spectra]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, out;
  bool omit_spectra = false;
  servotune::resonant_filter::HddBenchmarkOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--data" && has_value) {
      data = argv[++i];
    } else if (arg == "--out" && has_value) {
      out = argv[++i];
    } else if (arg == "--stride" && has_value) {
      options.stride = std::atoi(argv[++i]);
    } else if (arg == "--cases" && has_value) {
      options.cases.clear();
      const std::string list = argv[++i];
      for (size_t at = 0; at < list.size();) {
        const size_t comma = list.find(',', at);
        options.cases.push_back(std::atoi(list.substr(at, comma - at).c_str()));
        at = comma == std::string::npos ? list.size() : comma + 1;
      }
    } else if (arg == "--omit-spectra") {
      omit_spectra = true;
    } else {
      return Usage();
    }
  }
  if (data.empty() || out.empty()) return Usage();
  auto request = servotune::resonant_filter::LoadHddBenchmark(data, options);
  if (!request.ok()) {
    std::fprintf(stderr, "make_hdd_request: %s\n", request.status().ToString().c_str());
    return 2;
  }
  request->set_omit_spectra(omit_spectra);
  if (auto s = servotune::WriteJsonFile(out, *request); !s.ok()) {
    std::fprintf(stderr, "make_hdd_request: %s\n", s.ToString().c_str());
    return 1;
  }
  return 0;
}
