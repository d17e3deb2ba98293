// A simulated machine for learning trials (DESIGN.md §7, issue 8): a continuous-time MIMO plant in
// modal form (M 5.21)
//
//   G(s) = sum_i c_i b_i^T / (s^2 + 2 zeta_i w_i s + w_i^2)   (rigid modes: w_i = 0),
//
// driven through a zero-order hold at the controller's T_s and simulated exactly between samples
// (the ZOH discretisation at T_s / 8, applied 8 times per held input); a diagonal discrete feedback
// controller K_i (PD/PID + notch, Tustin at T_s) on e = r - y at the samples; and the reference of
// point-to-point moves. A trial applies u_ff (n_u x N), and returns the sampled error e[k] and the
// continuous-time error e(t) on the grid T_s / 8 (RMS per output).
#pragma once

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "servotune/sdk/lti/biquad.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/ilc.pb.h"

namespace servotune::sim {

// Evaluations of the continuous error per controller sample.
inline constexpr int kFineSteps = 8;

struct TrialOutcome {
  Eigen::MatrixXd error;               // e[k] = r(k T_s) - y(k T_s), n_y x N
  Eigen::MatrixXd rate_error;          // e'[k] = r'(k T_s) - y'(k T_s), n_y x N (the state's rate)
  Eigen::MatrixXd continuous_error;    // e(t) at t = k T_s / 8, n_y x 8N
  std::vector<double> rms_continuous;  // per output
  std::vector<double> rms_on_sample;   // per output
};

class SimulatedMachine {
 public:
  // Validates the plant file (errors name the field, e.g. "modes[1].b: 3 values for 2 inputs").
  static StatusOr<SimulatedMachine> Create(const v1::IlcSimPlant& plant);

  int outputs() const { return static_cast<int>(plant_.outputs_size()); }
  int inputs() const { return static_cast<int>(plant_.inputs_size()); }
  int samples() const { return samples_; }
  double sample_time_s() const { return plant_.sample_time_s(); }
  const v1::IlcSimPlant& plant() const { return plant_; }

  // r_o^(m)(t) of the moves (m = 0..4).
  double Reference(int output, double t, int order) const;

  // One trial with the feedforward u_ff (n_u x N), from rest.
  StatusOr<TrialOutcome> Run(const Eigen::MatrixXd& feedforward) const;

  // The parts of an IlcRequest this machine knows: T_s, names, units, the reference samples with
  // derivatives up to order `orders` - 1, and the update model (masses, dampings, stiffnesses,
  // and the feedback controllers as biquads).
  v1::IlcRequest BaseRequest(int orders) const;

 private:
  v1::IlcSimPlant plant_;
  int samples_ = 0;
  Eigen::MatrixXd a_fine_, b_fine_, c_;  // ZOH at T_s / 8
  Eigen::MatrixXd c_rate_;               // y' = c_rate_ x (the modal velocities)
  std::vector<std::optional<lti::BiquadCascade>> feedback_;
};

// The controller of one axis: (kp + ki/s + kd s/(1 + s/w_lp)) times the notch, Tustin at T_s;
// nullopt when kp = ki = kd = 0 (open loop).
StatusOr<std::optional<lti::BiquadCascade>> FeedbackController(const v1::IlcSimFeedback& k,
                                                               double sample_time_s);

}  // namespace servotune::sim
