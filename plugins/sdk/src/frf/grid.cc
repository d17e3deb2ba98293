#include <algorithm>
#include <cmath>

#include "servotune/sdk/frf.h"

namespace servotune::frf {

int NearestIndex(const Eigen::ArrayXd& freq_hz, double f_hz) {
  const double* begin = freq_hz.data();
  const double* end = begin + freq_hz.size();
  const int upper = static_cast<int>(std::lower_bound(begin, end, f_hz) - begin);
  if (upper == 0) return 0;
  if (upper == freq_hz.size()) return upper - 1;
  return std::log(freq_hz(upper) / f_hz) < std::log(f_hz / freq_hz(upper - 1)) ? upper : upper - 1;
}

}  // namespace servotune::frf
