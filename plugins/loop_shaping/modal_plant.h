// The plant of B Def. 8, eq. (3): a sum of second-order modes
//
//   P(s) = sum_{i rigid} c_i b_i^T / s^2 + sum_{i flexible} c_i b_i^T / (s^2 + 2 zeta_i w_i s +
//   w_i^2)
//
// (c_i b_i^T the rank-one residue, w_i [rad/s]), its realisation and the static sums that Props. 9
// and 11 decompose. Read from the mode schema of the ILC plant files (servotune.v1.IlcSimMode:
// omega_hz, zeta, b, c).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/ilc.pb.h"

namespace servotune::loop_shaping {

struct Mode {
  double omega_rad_s = 0.0;  // 0: a rigid-body mode
  double zeta = 0.0;
  Eigen::VectorXd b;  // n_u
  Eigen::VectorXd c;  // n_y
  int request_index = 0;

  Eigen::MatrixXd Residue() const { return c * b.transpose(); }
  double omega_hz() const;
};

struct ModalPlant {
  int n = 0;                   // inputs = outputs
  std::vector<Mode> rigid;     // omega = 0, in request order
  std::vector<Mode> flexible;  // by increasing frequency (stable sort)

  // sum_{rigid} c_i b_i^T: P_rb(s) = RigidBodyResidue() / s^2 (the proof of Prop. 9).
  Eigen::MatrixXd RigidBodyResidue() const;
  // sum over flexible[first, first + count) of c_i b_i^T / w_i^2: the parts of P_flex(0) in
  // Assumption 10 (count is clipped at the end).
  Eigen::MatrixXd FlexibleStaticGain(int first, int count) const;
  // States per mode, in the order rigid then flexible: [q, q'] for a rigid-body mode and the
  // energy coordinates [w q, q'] for a flexible one (x1' = w x2, x2' = -w x1 - 2 zeta w x2 + b^T u,
  // y = sum c x1 / w), so the flexible blocks are balanced. Continuous, D = 0.
  lti::StateSpace Realisation() const;
  // The state indices of flexible mode k in Realisation().
  int FlexibleStateIndex(int k) const { return 2 * static_cast<int>(rigid.size()) + 2 * k; }
};

// Checks every mode (field "<field>[i].b" etc.): b and c of one length n >= 1 each (the plant must
// be square, Def. 8), finite, omega_hz >= 0, zeta > 0 for a flexible mode; at least one rigid-body
// mode, their residues of rank n (Prop. 9 needs P_rb invertible), at least one flexible mode.
StatusOr<ModalPlant> ReadModalPlant(const google::protobuf::RepeatedPtrField<v1::IlcSimMode>& modes,
                                    const std::string& field = "modes");

}  // namespace servotune::loop_shaping
