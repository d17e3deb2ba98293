// A resonant_filter request built from the dual-stage HDD benchmark data
// (shared/data/hdd_benchmark: frf_case<n>.csv with columns freq_hz, gp, gv, d as _re/_im pairs,
// discrete-time FRFs at T_s = 1/50400 s). Used by the tests, the benchmark and make_hdd_request.
#pragma once

#include <string>
#include <vector>

#include "servotune/sdk/status.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune::resonant_filter {

// The benchmark's sample time, 1 / (7200/60 * 420) s.
inline constexpr double kHddSampleTimeS = 1.0 / 50400.0;

struct HddBenchmarkOptions {
  std::vector<int> cases = {1, 2, 3, 4, 5, 6, 7, 8, 9};  // 1-based case numbers
  int stride = 1;  // keep every stride-th grid point (1 = the full 1 Hz grid of 25 101 points)
};

// Reads frf_case<n>.csv of `directory` into a request with the benchmark's T_s, spectrum_bin_hz
// the file's grid spacing (1 Hz: d's DFT bins, also when thinned) and the method's defaults; case
// names "case <n>". The FRFs leave freq_hz empty (the request's grid).
StatusOr<v1::ResonantFilterRequest> LoadHddBenchmark(const std::string& directory,
                                                     const HddBenchmarkOptions& options = {});

}  // namespace servotune::resonant_filter
