// The process sensitivity SG_i = (1 + G_i K_i)^-1 G_i of one axis of the update model
// (M 5.30-5.31), discrete at the controller's T_s: u_ff[k] -> y[k] with u = u_ff + K_i (0 - y). G_i
// is the ZOH discretisation of 1 / (m s^2 + b s + k) (or a given discrete model), K_i a biquad
// cascade. Signals are applied by simulation from rest, so the lifted N x N matrix
// (lower-triangular Toeplitz, M 1.13) is never formed; its transpose is applied by time reversal.
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"

namespace servotune::ilc {

class ProcessSensitivity {
 public:
  // plant: discrete SISO with D = 0 when there is feedback (no algebraic loop); feedback: K_i at
  // the plant's sample time, or none (open loop, SG = G). `field` names the axis in errors.
  static StatusOr<ProcessSensitivity> Create(lti::StateSpace plant,
                                             std::optional<lti::BiquadCascade> feedback,
                                             const std::string& field);

  // The continuous rigid body 1 / (mass s^2 + damping s + stiffness) with a ZOH at T_s.
  static StatusOr<lti::StateSpace> RigidBody(double mass, double damping, double stiffness,
                                             double sample_time_s);

  // y = SG u from rest (u and y of the same length; may alias).
  void Apply(const double* u, double* y, Eigen::Index samples) const;
  Eigen::VectorXd Apply(const Eigen::VectorXd& u) const;
  // g_c = SG u_c for the columns u_c (each `samples` long), all in one pass, reduced on the fly
  // to the Gram matrix G'G and G'e (e: `samples` values), so G (N x P) is never stored.
  void GramOfColumns(const std::vector<const double*>& inputs, Eigen::Index samples,
                     const double* e, Eigen::MatrixXd* gram, Eigen::VectorXd* cross) const;
  // SG^T v for the N x N lifted SG: reverse, apply, reverse.
  Eigen::VectorXd ApplyTranspose(const Eigen::VectorXd& v) const;
  // The Markov parameters h[0..samples-1] (the first column of the lifted SG).
  Eigen::VectorXd ImpulseResponse(Eigen::Index samples) const;

  const lti::StateSpace& plant() const { return plant_; }
  // The closed loop u_ff -> y as one discrete state-space model (plant states, then controller).
  const lti::StateSpace& closed_loop() const { return closed_loop_; }

 private:
  lti::StateSpace plant_;
  lti::StateSpace closed_loop_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> a_rows_;  // A_cl
};

// A biquad cascade as a state-space model: each section in direct form II transposed,
// w = b0 v + s1, s1' = b1 v - a1 w + s2, s2' = b2 v - a2 w, in series after the gain.
lti::StateSpace CascadeStateSpace(const lti::BiquadCascade& cascade);

}  // namespace servotune::ilc
