// Continuous -> discrete by the Tustin (bilinear) map with frequency pre-warping:
//
//   s = c (1 - z^-1) / (1 + z^-1),   c = 2 / T_s (no pre-warp),  c = w_0 / tan(w_0 T_s / 2)
//   (pre-warp)
//
// with w_0 = 2 pi f_0 [rad/s]. The discrete response at f equals the continuous one at the
// equivalent frequency f' = (c / 2 pi) tan(pi f T_s): f' = f exactly at f = f_0, so a notch or peak
// lands where it was designed. f_0 = 0 means no pre-warp; f_0 must be below Nyquist 1/(2 T_s).
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/lti/transfer_function.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

// The constant c of the map [rad/s]; checks T_s > 0 and 0 <= f_0 < Nyquist.
StatusOr<double> TustinConstant(double sample_time_s, double prewarp_hz);

// f' = (c / 2 pi) tan(pi f T_s) [Hz] for every f of the grid (f < Nyquist): the continuous
// frequency at which the continuous filter takes the value its Tustin image takes at f. Lets a
// plugin evaluate parametrised filters "as implemented" without building biquads. c from
// TustinConstant.
Eigen::ArrayXd TustinEquivalentFrequencyHz(const Eigen::ArrayXd& freq_hz, double sample_time_s,
                                           double tustin_constant);

// One section (num_s[0] s^2 + num_s[1] s + num_s[2]) / (den_s[0] s^2 + den_s[1] s + den_s[2]),
// coefficients in descending powers of s (pad lower orders with leading zeros: a first-order
// section is [0, b1, b0] / [0, a1, a0]), mapped with the constant c and normalised to a0 = 1. Fails
// when the mapped a0 = den_s(c) vanishes.
StatusOr<Biquad> TustinSection(const Eigen::Vector3d& num_s, const Eigen::Vector3d& den_s,
                               double tustin_constant);

// A proper continuous transfer function as a cascade of biquads: its zeros and poles grouped into
// second-order sections (complex roots with their conjugates, real roots in pairs, one first-order
// section for an odd order), each zero pair with the nearest pole pair, every section mapped by
// Tustin pre-warped at prewarp_hz (0 = none). The leading-coefficient ratio goes into the cascade
// gain.
StatusOr<BiquadCascade> Tustin(const ContinuousTf& tf, double sample_time_s, double prewarp_hz);

// The same map by direct polynomial substitution into the whole transfer function, giving one
// rational function in z^-1 (num and den multiplied by (1 + z^-1)^n, n = deg den). Fine for low
// orders; Tustin() is the numerically sound form for high orders.
StatusOr<DiscreteTf> TustinTf(const ContinuousTf& tf, double sample_time_s, double prewarp_hz);

// The same map on a state-space model (any number of inputs and outputs): with M = (c I - A)^-1,
//   A_d = M (c I + A),  B_d = sqrt(2c) M B,  C_d = sqrt(2c) C M,  D_d = D + C M B,
// whose transfer function is H(c (z - 1) / (z + 1)) (the split of 2c between B_d and C_d keeps
// them of one size). Needs a continuous model; fails when c I - A is singular (a pole at s = c).
StatusOr<StateSpace> Tustin(const StateSpace& continuous, double sample_time_s, double prewarp_hz);

}  // namespace servotune::lti
