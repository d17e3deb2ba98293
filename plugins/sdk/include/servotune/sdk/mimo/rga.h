// Relative gain array (M 1.9): Lambda(G) = G .* (G^-1)^T, per frequency of a square FRF.
// Lambda is independent of input and output scaling and its rows and columns sum to 1; a pairing
// is good where Lambda is close to the identity.
#pragma once

#include <Eigen/Dense>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/status.h"

namespace servotune::mimo {

// (1.9) for one non-singular square matrix. A singular or non-square g is an invalid argument
// naming `name`.
StatusOr<Eigen::MatrixXcd> RelativeGainArray(const Eigen::MatrixXcd& g,
                                             const std::string& name = "matrix");

// (1.9) at every grid point of a square FRF; the result has the grid, size and names of `plant`.
StatusOr<frf::Frf> RelativeGainArray(const frf::Frf& plant);

// The RGA number ||Lambda - I||_sum = sum_ij |Lambda_ij - delta_ij| (Skogestad & Postlethwaite
// 3.4): 0 for a diagonal (decoupled) matrix, large where the chosen pairing is poor.
double RgaNumber(const Eigen::MatrixXcd& rga);
// The RGA number at every grid point of an RGA FRF (from RelativeGainArray).
Eigen::ArrayXd RgaNumber(const frf::Frf& rga);

}  // namespace servotune::mimo
