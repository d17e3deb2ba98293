// A LoopShapingRequest read and checked before any work (DESIGN.md §2): every error names the field
// and the value; the defaults of the proto's "0: ..." fields filled in.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "modal_plant.h"
#include "ncf_synthesis.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/loop_shaping.pb.h"
#include "weights.h"

namespace servotune::loop_shaping {

struct DesignInputs {
  ModalPlant plant;
  std::vector<std::string> output_names, input_names;
  WeightOptions weights;
  NcfOptions ncf;
  double assumption10_max_ratio = 0.5;
  double sample_time_s = 0.0;  // 0: continuous forms only
  double prewarp_hz = 0.0;
  int max_biquad_order = 60;
  double performance_low_hz = 0.0, performance_high_hz = 0.0;
  Eigen::ArrayXd freq_hz;            // empty: the default grid
  std::optional<frf::Frf> measured;  // n x n
};

StatusOr<DesignInputs> ReadRequest(const v1::LoopShapingRequest& request);

}  // namespace servotune::loop_shaping
