// Every approach of M Table 2.1 (and the MIMO multirate controller of M 3.4) as one linear law from
// the desired state trajectory x^ (M 2.3) to the input u[k] at the controller's sample time delta:
//
//   w[i N + p] = (next x^((i+1) N delta) + now x^(i N delta))_p,   p = 0..N-1   (frame FIR)
//   u = W w   (an optional discrete filter at delta, run as a bounded response, M 2.13-2.17)
//
// single rate (2.11-2.12): N = 1, w[k] = r[k+1] = C x^((k+1) delta), W = G~_d^-1;
// multirate (2.23, 3.24-3.25) and additive (2.81): w = E B^-1 (x^[i+1] - A x^[i]) of the tracked
//   states, W = I (none);
// multiplicative (2.95-2.97): w = r_sr from the lifted inverse of G_mr, W = G_sr^-1.
#pragma once

#include <Eigen/Dense>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "model.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::multirate_ff {

struct FeedforwardLaw {
  std::string kind;
  std::string description;
  int frame_samples = 1;                  // N
  Eigen::MatrixXd next, now;              // (N m) x n, on x^ in the model's coordinates
  std::optional<lti::StateSpace> filter;  // W, discrete at delta, m x m
  // The rows P of x that the law tracks exactly at every frame on the design model (C for the
  // single-rate law: output tracking at every sample).
  Eigen::MatrixXd tracked;
  std::vector<int> multiplicities;  // multirate/additive: sigma_l per input
  double sigma_c1 = std::numeric_limits<double>::quiet_NaN();
  double d_star_mr = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXcd controller_poles;  // the poles of W (empty: all at z = 0)
  std::vector<std::string> warnings;
};

// (2.11)-(2.17). Needs C B_d invertible (discrete relative degree 1).
StatusOr<FeedforwardLaw> SingleRateLaw(const Model& model, double delta);

// (2.23) / (3.24): state tracking of the whole model every frame with the given multiplicities
// (SISO: {n}). `field` names the approach for errors about the multiplicities.
StatusOr<FeedforwardLaw> MultirateLaw(const Model& model, double delta,
                                      const std::vector<int>& multiplicities,
                                      const std::string& field);

// (2.68)-(2.81): state tracking of the selected modes only (modal models), multiplicities over
// their nu states (SISO: {nu}).
StatusOr<FeedforwardLaw> AdditiveLaw(const Model& model, double delta,
                                     const std::vector<int>& modes,
                                     const std::vector<int>& multiplicities,
                                     const std::string& field);

}  // namespace servotune::multirate_ff
