// The mode_shape plugin's explanations (explanation.h).
#include "explanation.h"

#include "servotune/sdk/text.h"

namespace servotune::mode_shape {

std::string ExplainNoResonance(double f_lo_hz, double f_hi_hz) {
  return Format(
      "The loci enter the circle at %.4g-%.4g Hz where the plant has no "
      "resonance: no notch is placed there. ",
      f_lo_hz, f_hi_hz);
}

std::string ExplainInsideCircle(double distance, double f_hz, double radius) {
  return Format(
      "With the directional notches the loci still come within %.4g of -1 at "
      "%.4g Hz (circle radius %.4g).",
      distance, f_hz, radius);
}

}  // namespace servotune::mode_shape
