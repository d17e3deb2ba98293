// Frequency response data (DESIGN.md §2): a strictly increasing grid f_k [Hz] and a complex
// outputs x inputs matrix per grid point. Stored as one K x (outputs*inputs) complex array, column
// o*inputs + i holding entry (o, i) over frequency, so a whole constraint family over the grid is
// one vectorised Eigen expression.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::v1 {
class FrequencyResponse;
}

namespace servotune::frf {

using Complex = std::complex<double>;

struct Frf {
  Eigen::ArrayXd freq_hz;  // K, strictly increasing, > 0 [Hz]
  int outputs = 0;
  int inputs = 0;
  Eigen::ArrayXXcd values;     // K x (outputs*inputs)
  double sample_time_s = 0.0;  // 0 = continuous-time data
  std::vector<std::string> output_names;
  std::vector<std::string> input_names;
  std::string name;

  Frf() = default;
  // A zero FRF of the given size on the grid.
  Frf(Eigen::ArrayXd freq, int outputs, int inputs);

  int points() const { return static_cast<int>(freq_hz.size()); }
  int column(int o, int i) const { return o * inputs + i; }
  // Entry (o, i) over frequency, as a K-vector.
  auto entry(int o, int i) { return values.col(column(o, i)); }
  auto entry(int o, int i) const { return values.col(column(o, i)); }
  // The outputs x inputs matrix at grid point k.
  Eigen::MatrixXcd at(int k) const;
  void set(int k, const Eigen::MatrixXcd& m);
  Eigen::ArrayXd omega_rad_s() const { return 2.0 * EIGEN_PI * freq_hz; }
};

}  // namespace servotune::frf
