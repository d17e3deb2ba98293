// Input checks shared by the mimo module: the sizes a function relies on, reported as a Status that
// names the argument (the caller adds its own prefix with Status::WithFieldPrefix). Full FRF
// validation (NaN/Inf, grid monotonicity) is the frf module's; these checks are what the mimo maths
// needs to not read out of bounds or divide by an empty grid.
#pragma once

#include <string>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"
#include "servotune/sdk/text.h"

namespace servotune::mimo::internal {

// values is K x (outputs*inputs), K = freq_hz.size() >= min_points, outputs, inputs >= 1.
Status CheckShape(const frf::Frf& f, const std::string& name, int min_points = 1);
// As CheckShape, and outputs == inputs.
Status CheckSquare(const frf::Frf& f, const std::string& name, int min_points = 1);
// b has the grid of a (frf::SameGrid: same size, frequencies equal to a relative 1e-9).
Status CheckSameGrid(const frf::Frf& a, const std::string& a_name, const frf::Frf& b,
                     const std::string& b_name);
// freq_hz finite, positive, strictly increasing (frf::ValidateGrid; what crossing interpolation
// in log f needs).
Status CheckGrid(const Eigen::ArrayXd& freq_hz, const std::string& name);
// f.at(k) into a preallocated outputs x inputs matrix (no allocation in per-frequency loops).
inline void MatrixAt(const frf::Frf& f, int k, Eigen::MatrixXcd* m) {
  for (int o = 0; o < f.outputs; ++o)
    for (int i = 0; i < f.inputs; ++i) (*m)(o, i) = f.values(k, o * f.inputs + i);
}

// The field of the matrix at grid point k, "plant.values[17]", and the start of its message,
// "at 12.5 Hz: ".
std::string PointField(const std::string& name, int k);
std::string AtHz(double freq_hz);

}  // namespace servotune::mimo::internal
