// Local directionality compensation (B Section III): the static real decouplings of Procedure 13,
// Steps 1 and 3, and the check of Assumption 10.
//
//  Prop. 9:  P_rb = R / s^2 with R = sum_{rigid} c_i b_i^T real; R = U S V^T gives
//            T_y1 = U^-1 = U^T and T_u1 = V^-T = V, so T_y1 P_rb T_u1 = S / s^2 is diagonal.
//  Prop. 11: P_flex(0) = sum_{flexible} c_i b_i^T / w_i^2 = U2 S2 V2^T gives T_y2 = U2^T and
//            T_u2 = V2, diagonalising P_flex at s = 0 and so, under Assumption 10, in [f_2, f_4].
//  Ass. 10:  the first n flexible modes dominate P_flex(0): with F_1 their sum and F_r the sum of
//            the others, ratio = sigma_max(F_r) / sigma_min(F_1) <= max_ratio (">>": by default at
//            least a factor 2).
//
// The targeted direction j is the singular pair (u_j, v_j) of P_flex(0) that carries the first
// resonance: the largest |u_j^T c_1 b_1^T v_j|, with the alignment |u_j^T c_1 b_1^T v_j| /
// ||c_1 b_1^T|| in [0, 1].
#pragma once

#include <Eigen/Dense>

#include "modal_plant.h"
#include "servotune/sdk/status.h"

namespace servotune::loop_shaping {

struct Directionality {
  Eigen::MatrixXd t_u1, t_y1;
  Eigen::VectorXd rigid_body_singular_values;
  Eigen::MatrixXd t_u2, t_y2;
  Eigen::VectorXd flexible_singular_values;
  double assumption10_ratio = 0.0;
  int target = 0;
  double alignment = 0.0;

  Eigen::VectorXd target_input_direction() const { return t_u2.col(target); }   // v_j
  Eigen::VectorXd target_output_direction() const { return t_y2.row(target); }  // u_j
};

// Fails (kInvalidArgument, field `ratio_field`) when Assumption 10 does not hold.
StatusOr<Directionality> LocalDirectionality(const ModalPlant& plant, double max_ratio,
                                             const std::string& ratio_field);

}  // namespace servotune::loop_shaping
