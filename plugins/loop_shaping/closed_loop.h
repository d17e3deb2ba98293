// The closed loop of the plant P and a controller C in negative feedback u = -C y: its poles, the
// pole the first resonance becomes (Table I), the process sensitivity SP = (I + P C)^-1 P by
// direction, the NCF margin achieved on a grid and the generalized Nyquist test.
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/mimo/loci.h"
#include "servotune/sdk/status.h"

namespace servotune::loop_shaping {

using Complex = std::complex<double>;

// Natural frequency [Hz] and damping of a pole.
double PoleHz(Complex pole);
double PoleDamping(Complex pole);

struct ClosedLoopPoles {
  Eigen::VectorXcd poles;
  double abscissa = 0.0;  // max Re [rad/s]
  bool stable = false;    // abscissa < 0
};

// P strictly proper (D = 0), both continuous.
StatusOr<ClosedLoopPoles> ClosedLoopEigenvalues(const lti::StateSpace& plant,
                                                const lti::StateSpace& controller);

// The closed-loop poles with Im >= 0 whose natural frequency lies in [low_hz, high_hz], by
// frequency.
std::vector<Complex> PolesInBand(const Eigen::VectorXcd& poles, double low_hz, double high_hz);

// The root locus of P under t C, t from 0 (the open-loop poles of P and C) to 1, followed from
// the open-loop pole nearest `plant_pole`: at each step the eigenvalue nearest the linear
// prediction is taken when it is at most half as far as the next nearest, otherwise the step is
// halved. The closed-loop pole that the plant pole becomes.
StatusOr<Complex> TrackPole(const lti::StateSpace& plant, const lti::StateSpace& controller,
                            Complex plant_pole);

struct SensitivityDirections {
  Eigen::ArrayXXd singular_values;  // K x n, decreasing
  Eigen::ArrayXd targeted;          // |u^T SP v|
  Eigen::ArrayXXd others;           // K x (n-1): sigma(U_perp^T SP V_perp)
};

// SP on the common grid of P and C (outputs u: orthogonal output basis with the targeted
// direction as column j, v likewise for the input).
StatusOr<SensitivityDirections> ProcessSensitivityByDirection(const frf::Frf& plant,
                                                              const frf::Frf& controller,
                                                              const Eigen::MatrixXd& u,
                                                              const Eigen::MatrixXd& v, int j);

// max over the grid of sigma_max([I; K] (I - P K)^-1 [I, P]) for the positive-feedback pair
// (P_s, K_s): the four-block norm that gamma bounds.
StatusOr<double> FourBlockPeak(const frf::Frf& shaped_plant, const frf::Frf& shaped_controller);

// Max over the grid points with f in [low_hz, high_hz] of each column block (row maximum of a
// K x m array over those rows); -inf when no point lies in the band.
double MaxInBand(const Eigen::ArrayXd& freq_hz, const Eigen::ArrayXXd& values, double low_hz,
                 double high_hz);

// The generalized Nyquist test of L = P C with the controller's right-half-plane poles as the
// open-loop unstable ones (P's poles are at 0 or stable).
StatusOr<mimo::NyquistResult> NyquistOfLoop(const frf::Frf& plant, const frf::Frf& controller,
                                            const lti::StateSpace& controller_model);

}  // namespace servotune::loop_shaping
