// Where a quantity over a frequency grid and a set of channels (loops, loci) is smallest: the
// answer every margin and clearance function of the mimo module gives.
#pragma once

#include <limits>

namespace servotune::mimo {

struct GridMinimum {
  double value = std::numeric_limits<double>::infinity();  // +inf on an empty grid
  double freq_hz = 0.0;                                    // grid frequency where it occurs [Hz]
  int index = -1;                                          // grid index k
  int channel = -1;                                        // loop / locus / entry index
};

}  // namespace servotune::mimo
