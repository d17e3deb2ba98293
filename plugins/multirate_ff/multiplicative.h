// Multirate feedforward with multiplicative decomposition, M (2.82)-(2.99): G~_d = G_mr G_sr, where
// G_mr = (A_mr, B_mr, C_mr, I) carries the poles of the chosen modes and G_sr = (A_sr, B_sr, C_sr,
// D~) the chosen zeros of G~_d. r_sr from the lifted inverse of G_mr tracks x_mr every nu samples
// (2.95); u = G_sr^-1 r_sr (2.96)-(2.97), run forward.
//
// The factorisation is read off in the coordinates S = [V, V_x] (V: the A~-invariant subspace of
// the chosen modes' poles, V_x: the A_x-invariant subspace of the chosen zeros): there A~ is block
// upper triangular with A_12 = B_1 D~^-1 C_2, which is the product (2.93) itself; the thesis's
// projector (2.83)-(2.87) and Sylvester step (2.91)-(2.92) arrive at the same coordinates up to a
// change of basis inside each block, which leaves u unchanged.
#pragma once

#include <string>
#include <vector>

#include "feedforward_law.h"
#include "zeros.h"

namespace servotune::multirate_ff {

enum class ZeroGroup { kIntrinsic, kDiscretization };

// SISO modal models. `field` names the approach: errors about the zero assignment name
// field + ".single_rate_zeros" (wrong count; a zero outside the unit circle, which (2.97) run
// forward cannot invert).
StatusOr<FeedforwardLaw> MultiplicativeLaw(const Model& model, double delta,
                                           const std::vector<int>& modes, ZeroGroup single_rate,
                                           const DiscreteZeros& zeros, const std::string& field);

}  // namespace servotune::multirate_ff
