// A reproducible matrix with entries in [-1, 1) (a fixed linear congruential sequence), for unit
// tests that need generic dense matrices without a random-number dependency.
#pragma once

#include <Eigen/Dense>

namespace servotune::testing {

inline Eigen::MatrixXd PseudorandomMatrix(int rows, int cols, unsigned seed) {
  Eigen::MatrixXd m(rows, cols);
  unsigned state = seed;
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) {
      state = 1664525u * state + 1013904223u;
      m(i, j) = 2.0 * (state / 4294967296.0) - 1.0;
    }
  return m;
}

}  // namespace servotune::testing
