// Reading and validating a ResonantFilterRequest (resonant_filter.h): the plant cases on the one
// grid and the settings with their defaults (defaults.h). Errors name the field and the value,
// e.g. "cases[3].g_vcm.re[17]: NaN is not finite".
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/resonant_filter.pb.h"

namespace servotune::resonant_filter {

// The request's data on one grid: K frequencies x C cases.
struct LoopData {
  Eigen::ArrayXd freq_hz;
  Eigen::ArrayXXcd gp, gv, d;  // K x C
  std::vector<std::string> names;
  int points() const { return static_cast<int>(freq_hz.size()); }
  int cases() const { return static_cast<int>(gp.cols()); }
};

// The settled options (defaults applied).
struct Settings {
  double sample_time_s = 0;
  std::vector<double> frequencies_hz;  // given, or (after Design picks them) the peaks of |S d|
  bool identified = false;             // frequencies_hz picked, not given
  int n_filters = 0;
  double min_spacing_hz = 0;
  double zeta_r = 0;
  bool pzt = true, vcm = true;
  double margin = 0.5;  // 1/|w_s|, linear
  bool stroke_limit = true, phase_condition = true;
  double tolerance = 0;
  int max_iterations = 0;
  double trust_region = 0;
  conic::Backend backend = conic::Backend::kNative;
  bool full_grid = false;
  bool omit_spectra = false;
  double spectrum_bin_hz = 0;  // B of d's DFT; 0 = one grid point per bin
};

Status ReadRequest(const v1::ResonantFilterRequest& request, LoopData* data, Settings* settings);

}  // namespace servotune::resonant_filter
