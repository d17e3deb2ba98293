#include "hdd_benchmark.h"

#include <Eigen/Dense>

#include "servotune/sdk/frf_io.h"

namespace servotune::resonant_filter {
namespace {

// A 1 x 1 FrequencyResponse on the request grid (freq_hz left empty), every stride-th point.
void FillChannel(const Eigen::ArrayXcd& values, int stride, const std::string& name,
                 v1::FrequencyResponse* proto) {
  proto->set_outputs(1);
  proto->set_inputs(1);
  proto->set_sample_time_s(kHddSampleTimeS);
  proto->set_name(name);
  for (Eigen::Index k = 0; k < values.size(); k += stride) {
    proto->add_re(values[k].real());
    proto->add_im(values[k].imag());
  }
}

}  // namespace

StatusOr<v1::ResonantFilterRequest> LoadHddBenchmark(const std::string& directory,
                                                     const HddBenchmarkOptions& options) {
  if (options.stride < 1) {
    return InvalidArgument("stride", std::to_string(options.stride) + " is not positive");
  }
  if (options.cases.empty()) return InvalidArgument("cases", "no case selected");
  v1::ResonantFilterRequest request;
  request.set_sample_time_s(kHddSampleTimeS);
  Eigen::ArrayXd grid;
  for (size_t i = 0; i < options.cases.size(); ++i) {
    const int n = options.cases[i];
    const std::string field = "cases[" + std::to_string(i) + "]";
    if (n < 1 || n > 9) return InvalidArgument(field, std::to_string(n) + " is not in 1..9");
    const std::string path = directory + "/frf_case" + std::to_string(n) + ".csv";
    StatusOr<frf::CsvChannels> csv = frf::ReadComplexCsv(path);
    if (!csv.ok()) return csv.status();
    const Eigen::ArrayXcd* gp = csv->Find("gp");
    const Eigen::ArrayXcd* gv = csv->Find("gv");
    const Eigen::ArrayXcd* d = csv->Find("d");
    if (!gp || !gv || !d) {
      return InvalidArgument(field, path + ": expected channels gp, gv and d");
    }
    if (grid.size() == 0) {
      grid = csv->freq_hz;
      if (grid.size() < 2) {
        return InvalidArgument(field, path + ": fewer than 2 grid points");
      }
      for (Eigen::Index k = 0; k < grid.size(); k += options.stride) request.add_freq_hz(grid[k]);
      // d is the DFT of a 1 s window: one bin per point of the file's 1 Hz grid, whatever the
      // stride (the RMS of e weights each kept point by the bins it stands for).
      request.set_spectrum_bin_hz(grid[1] - grid[0]);
    } else if (csv->freq_hz.size() != grid.size() || !(csv->freq_hz == grid).all()) {
      return InvalidArgument(field, path + ": grid differs from the first case's");
    }
    v1::ResonantFilterCase* c = request.add_cases();
    c->set_name("case " + std::to_string(n));
    FillChannel(*gp, options.stride, "G_p", c->mutable_g_pzt());
    FillChannel(*gv, options.stride, "G_v", c->mutable_g_vcm());
    FillChannel(*d, options.stride, "d", c->mutable_disturbance());
  }
  return request;
}

}  // namespace servotune::resonant_filter
