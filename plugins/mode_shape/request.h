// Reading and validating a ModeShapeRequest (mode_shape.h): the plant and controller on one grid,
// the decoupling, the side, and the search and tuning settings with their defaults (defaults.h).
// Errors name the field, e.g. "t_y.data[3]".
#pragma once

#include <Eigen/Dense>

#include "mode_shape.h"
#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/mode_shape.pb.h"

namespace servotune::mode_shape {

struct DesignInput {
  frf::Frf plant;       // H, n_o x n_i
  frf::Frf controller;  // C, r x r
  Eigen::MatrixXd t_u;  // n_i x r
  Eigen::MatrixXd t_y;  // r x n_o
  Side side = Side::kInput;
  int n_d = 0;                 // entries of a mode shape: n_i (input side) or n_o (output side)
  int r = 0;                   // decoupled loops
  int lines = 0;               // grid lines per mode in J
  double radius = 0.0;         // the loci circle
  double sample_time_s = 0.0;  // of the notches (0: continuous)
  ModeShapeOptions options;
  int grid() const { return plant.points(); }
  const Eigen::ArrayXd& freq_hz() const { return plant.freq_hz; }
};

StatusOr<DesignInput> ReadRequest(const v1::ModeShapeRequest& request);

}  // namespace servotune::mode_shape
