// The mode_shape plugin's explanations: where the loci enter the circle without a resonance to
// notch, and how far from the circle the directional notches leave them.
#pragma once

#include <string>

namespace servotune::mode_shape {

// The loci enter the circle at [f_lo, f_hi] Hz where the plant has no resonance.
std::string ExplainNoResonance(double f_lo_hz, double f_hi_hz);

// With the tuned directional notches the loci still come within `distance` of -1 at f_hz.
std::string ExplainInsideCircle(double distance, double f_hz, double radius);

}  // namespace servotune::mode_shape
