#include "directionality.h"

#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {

StatusOr<Directionality> LocalDirectionality(const ModalPlant& plant, double max_ratio,
                                             const std::string& ratio_field) {
  const int n = plant.n;
  Directionality d;
  // Prop. 9 on the (real) rigid-body residue.
  const Eigen::JacobiSVD<Eigen::MatrixXd> rb(plant.RigidBodyResidue(),
                                             Eigen::ComputeFullU | Eigen::ComputeFullV);
  d.t_y1 = rb.matrixU().transpose();  // U^-1
  d.t_u1 = rb.matrixV();              // V^-T
  d.rigid_body_singular_values = rb.singularValues();

  // Assumption 10: the first n flexible modes against the rest.
  const Eigen::MatrixXd first = plant.FlexibleStaticGain(0, n);
  const Eigen::MatrixXd rest = plant.FlexibleStaticGain(n, static_cast<int>(plant.flexible.size()));
  const Eigen::VectorXd s_first = Eigen::JacobiSVD<Eigen::MatrixXd>(first).singularValues();
  const double s_rest = Eigen::JacobiSVD<Eigen::MatrixXd>(rest).singularValues()[0];
  d.assumption10_ratio = s_rest == 0.0 ? 0.0 : s_rest / s_first[n - 1];
  if (!(d.assumption10_ratio <= max_ratio))
    return InvalidArgument(
        ratio_field,
        Format("Assumption 10 does not hold: the modes above the first %d flexible ones reach "
               "sigma_max = %.3g in P_flex(0) against sigma_min = %.3g of the first %d, a ratio "
               "%.3g > %.3g; Prop. 11 would not decouple the first resonances (add the missing "
               "low modes, or raise assumption10_max_ratio knowingly)",
               n, s_rest, s_first[n - 1], n, d.assumption10_ratio, max_ratio));

  // Prop. 11 on P_flex(0).
  const Eigen::JacobiSVD<Eigen::MatrixXd> flex(first + rest,
                                               Eigen::ComputeFullU | Eigen::ComputeFullV);
  d.t_y2 = flex.matrixU().transpose();
  d.t_u2 = flex.matrixV();
  d.flexible_singular_values = flex.singularValues();

  // The direction of the first resonance.
  const Eigen::MatrixXd r1 = plant.flexible.front().Residue();
  const double r1_norm = plant.flexible.front().c.norm() * plant.flexible.front().b.norm();
  for (int j = 0; j < n; ++j) {
    const double a =
        std::abs(flex.matrixU().col(j).dot(r1 * flex.matrixV().col(j))) / std::max(r1_norm, 1e-300);
    if (a > d.alignment) {
      d.alignment = a;
      d.target = j;
    }
  }
  return d;
}

}  // namespace servotune::loop_shaping
