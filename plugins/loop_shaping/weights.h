// The weighting functions of Procedure 13, all in plant coordinates (W_1 at the plant input,
// W_2 at its output, P_s = W_2 P W_1):
//
//  Steps 1, 2, 6 (classical): W_11(s) = T_u1 diag(k_i (s + w_1) / s) T_y1, integral action below
//      f_1; k_i = 1 / |(T_y1 P(j w_c) T_u1)_ii (1 + w_1 / j w_c) w_ro(j w_c)| scales every
//      decoupled loop to cross 1 at f_c (Step 6). W_2(s) = w_ro(s) I, w_ro = w_r^2 / (s^2 + 1.4 w_r
//      s + w_r^2) the roll-off (Def. 5, G2). Classical: W_1 = W_11.
//  Steps 3, 4 (extended): W_12(s) = e_j k_12 h(s) e_j^T with h(s) = (s / w_2) / (1 + s / w_3),
//      derivative action in [f_2, f_3] on the targeted direction j only; k_12 so that
//      ||W_11(j w_2)^-1 T_u2 W_12(j w_2) T_y2|| = derivative_gain (its size at f_2 against W_11).
//  Step 5: W_1 = W_11 + T_u2 W_12 T_y2, the parallel structure of Fig. 5.
//
// Since P_rb W_11 = U S diag(k) U^T (1 + w_1/s) / s^2, the classical loop is close to a scalar
// times I around f_c, and T_u2 W_12 T_y2 feeds the targeted output direction u_j back to the input
// direction v_j: velocity feedback on the first resonance.
#pragma once

#include <Eigen/Dense>

#include "directionality.h"
#include "modal_plant.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::loop_shaping {

struct WeightOptions {
  double crossover_low_hz = 0.0;      // f_1
  double crossover_high_hz = 0.0;     // f_2
  double damping_band_high_hz = 0.0;  // f_3
  double crossover_hz = 0.0;          // f_c
  double rolloff_hz = 0.0;            // f_ro
  double derivative_gain = 0.0;
};

struct Weights {
  lti::StateSpace w1, w2;
  Eigen::VectorXd loop_gains;   // k_i of W_11
  double derivative_k12 = 0.0;  // 0 for the classical design
};

// Steps 1, 2 and 6.
StatusOr<Weights> ClassicalWeights(const ModalPlant& plant, const Directionality& directions,
                                   const WeightOptions& options);

// Steps 3 to 5, on top of the classical W_11 and W_2.
StatusOr<Weights> MultivariableWeights(const Weights& classical, const Directionality& directions,
                                       const WeightOptions& options);

}  // namespace servotune::loop_shaping
