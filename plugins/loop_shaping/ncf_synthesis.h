// McFarlane-Glover normalised coprime factor H-infinity loop-shaping synthesis for a shaped plant
// P_s = [A B; C D] (McFarlane and Glover, IEEE TAC 37(6), 1992; the formulas of SLICOT SB10ID that
// Octave's ncfsyn calls). With R = I + D^T D, S = I + D D^T and A_r = A - B R^-1 D^T C:
//
//   control:  A_r^T X + X A_r - X B R^-1 B^T X + C^T S^-1 C = 0
//   filter:   A_r Z + Z A_r^T - Z C^T S^-1 C Z + B R^-1 B^T = 0
//   gamma_min = sqrt(1 + rho(X Z)),  gamma = factor * gamma_min  (factor > 1)
//   F = -R^-1 (D^T C + B^T X),  E = (1 - gamma^2) I + Z X
//   K_s:  A_K = A + B F + gamma^2 E^-1 Z C^T (C + D F),  B_K = gamma^2 E^-1 Z C^T,
//         C_K = B^T X,  D_K = -D^T,
//
// a POSITIVE feedback controller (u = K_s y) with ||[I; K_s] (I - P_s K_s)^-1 [I, P_s]||_inf <=
// gamma, i.e. robust stability margin 1/gamma against normalised coprime factor perturbations.
// Both Riccati equations are solved on a balanced realisation of P_s (the controller's transfer
// function does not depend on the realisation) by the sdk's Schur solver.
#pragma once

#include <string>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/riccati/care.h"
#include "servotune/sdk/status.h"

namespace servotune::loop_shaping {

struct NcfOptions {
  double gamma_factor = 1.1;  // > 1 (= 1 makes E singular: the optimal controller needs a
                              // descriptor reduction, SB10JD)
  bool balance = true;        // balance P_s's states before the Riccati solves
  riccati::CareOptions care;
};

struct NcfSummary {
  double gamma_min = 0.0;
  double gamma = 0.0;
  riccati::CareSummary control, filter;  // X and Z
  double e_rcond = 0.0;                  // reciprocal condition of E
  double time_s = 0.0;
  std::string FullReport() const;
};

// P_s continuous-time. kFailed when a Riccati equation has no stabilising solution (P_s not
// stabilisable / detectable) or E is singular.
StatusOr<lti::StateSpace> NcfSynthesis(const lti::StateSpace& shaped_plant,
                                       const NcfOptions& options, NcfSummary* summary);

}  // namespace servotune::loop_shaping
