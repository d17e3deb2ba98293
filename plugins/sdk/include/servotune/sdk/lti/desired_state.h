// The desired state trajectory of perfect tracking control (M 2.3): for a square, strictly proper
// continuous model x' = A x + B u, y = C x and references r_i(t), the state trajectory x^(t) along
// which y = r exactly in continuous time, bounded also for non-minimum-phase models.
//
// Computed in the normal form of the model (Isidori; the linear case of the thesis's controllable
// canonical form 2.24-2.41 and its SVD form 2.44-2.60, which give the same x^):
//   xi   = [r_i, r_i', ..., r_i^(rho_i - 1)]_i   (rho_i the relative degree of output i),
//   eta' = A_eta eta + A_eta_xi xi               (the zero dynamics, eig(A_eta) = the invariant
//   zeros), x^   = T^-1 [xi; eta].
// The zero dynamics are split into their stable part (Re <= 0), run forward from rest, and their
// unstable part (Re > 0), run backward from the final rest: M (2.32)-(2.37) and (2.55)-(2.60). For
// a polynomial reference both runs are exact (matrix exponentials of the Taylor data).
#pragma once

#include <Eigen/Dense>
#include <map>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/lti/trajectory.h"
#include "servotune/sdk/status.h"

namespace servotune::lti {

struct NormalForm {
  std::vector<int> relative_degrees;  // rho_i per output
  Eigen::MatrixXd decoupling;         // L (m x m), row i: c_i A^(rho_i - 1) B
  Eigen::MatrixXd t, t_inverse;       // [xi; eta] = T x
  Eigen::MatrixXd a_eta, a_eta_xi;    // eta' = A_eta eta + A_eta_xi xi

  int xi_size() const { return static_cast<int>(t.rows() - a_eta.rows()); }
  int eta_size() const { return static_cast<int>(a_eta.rows()); }
  // The invariant zeros of the model (eigenvalues of A_eta) [rad/s].
  Eigen::VectorXcd Zeros() const;
};

// Needs a square continuous model with D = 0, B of full column rank and an invertible decoupling
// matrix (a vector relative degree); errors name "model".
StatusOr<NormalForm> ComputeNormalForm(const StateSpace& continuous);

class DesiredState {
 public:
  // One reference per output. Before its first breakpoint the reference is zero, after its last it
  // is at rest, so the zero dynamics start and end in their steady states.
  static StatusOr<DesiredState> Create(const StateSpace& continuous,
                                       std::vector<PiecewisePolynomial> reference);

  // x^(t) for increasing times, as columns (n x times).
  Eigen::MatrixXd At(const std::vector<double>& times) const;

  // The steady state for r(t) = R e^(j omega t) (omega [rad/s]): x^(t) = X e^(j omega t); both
  // parts of the zero dynamics in their bounded (bilateral) steady state.
  Eigen::VectorXcd Phasor(const Eigen::VectorXcd& r, double omega_rad_s) const;

  const NormalForm& normal_form() const { return form_; }

 private:
  // xi^(k)(t) (right limit): the k-th derivative of the stacked xi.
  Eigen::VectorXd Xi(double t, int k) const;
  // The zero dynamics of one part (stable or unstable) on the event times.
  struct Part {
    Eigen::MatrixXd a, a_xi, basis;  // eta_part' = a eta_part + a_xi xi; eta = sum basis eta_part
  };
  Eigen::MatrixXd Propagate(const Part& part, const std::vector<double>& events,
                            bool backward) const;

  NormalForm form_;
  std::vector<PiecewisePolynomial> reference_;
  Part stable_, unstable_;
  int degree_ = 0;
};

}  // namespace servotune::lti
