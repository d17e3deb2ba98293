#include "servotune/sdk/lti/stable_inversion.h"

#include <string>

#include "lti/check.h"
#include "servotune/sdk/lti/invariant_subspace.h"

namespace servotune::lti {

StatusOr<StateSpace> ForwardShifted(const StateSpace& discrete) {
  if (Status s = discrete.Validate("model"); !s.ok()) return s;
  if (!discrete.discrete())
    return InvalidArgument("model.sample_time_s", "0: the forward shift needs a discrete model");
  if (!discrete.D.isZero(0.0))
    return InvalidArgument("model.D", "is not zero: the model is not strictly proper");
  StateSpace shifted = discrete;
  shifted.C = discrete.C * discrete.A;  // (2.9)
  shifted.D = discrete.C * discrete.B;
  return shifted;
}

StatusOr<StateSpace> Inverse(const StateSpace& system) {
  if (Status s = system.Validate("model"); !s.ok()) return s;
  if (system.inputs() != system.outputs())
    return InvalidArgument("model.D", std::to_string(system.outputs()) + " x " +
                                          std::to_string(system.inputs()) + " is not square");
  Eigen::FullPivLU<Eigen::MatrixXd> lu(system.D);
  if (!lu.isInvertible())
    return InvalidArgument("model.D", "is singular: the system has no proper inverse");
  const Eigen::MatrixXd d_inverse = lu.inverse();
  StateSpace inverse;  // (2.10)
  inverse.A = system.A - system.B * d_inverse * system.C;
  inverse.B = system.B * d_inverse;
  inverse.C = -d_inverse * system.C;
  inverse.D = d_inverse;
  inverse.sample_time_s = system.sample_time_s;
  return inverse;
}

StatusOr<BoundedResponse> SolveBounded(const StateSpace& discrete, const Eigen::MatrixXd& input) {
  if (Status s = discrete.Validate("model"); !s.ok()) return s;
  if (!discrete.discrete())
    return InvalidArgument("model.sample_time_s", "0: the bounded response needs a discrete model");
  if (input.rows() != discrete.inputs())
    return InvalidArgument("input", std::to_string(input.rows()) + " rows for " +
                                        std::to_string(discrete.inputs()) + " inputs");
  const Eigen::Index samples = input.cols();
  BoundedResponse out;
  out.output = Eigen::MatrixXd::Zero(discrete.outputs(), samples);
  out.state = Eigen::MatrixXd::Zero(discrete.states(), samples);
  if (samples == 0) return out;
  // (2.13): x = T [x_s; x_u], |lambda(A_s)| <= 1 < |lambda(A_u)|.
  auto split = BlockDiagonalize(discrete.A, InsideUnitCircle());
  if (!split.ok()) return split.status();
  const int ns = split->k, nu = discrete.states() - ns;
  const Eigen::MatrixXd b = split->t_inverse * discrete.B;
  const Eigen::MatrixXd bs = b.topRows(ns), bu = b.bottomRows(nu);
  Eigen::MatrixXd xs(ns, samples), xu(nu, samples);
  // (2.16) forward from x_s[-inf] = 0 with the input at rest: the steady state (I - A_s)^-1 B_s w.
  // A pole at z = 1 makes I - A_s singular; the minimum-norm steady state is then taken.
  if (ns > 0) {
    const Eigen::MatrixXd i_minus_a = Eigen::MatrixXd::Identity(ns, ns) - split->a1;
    xs.col(0) = i_minus_a.completeOrthogonalDecomposition().solve(bs * input.col(0));
    for (Eigen::Index k = 0; k + 1 < samples; ++k)
      xs.col(k + 1) = split->a1 * xs.col(k) + bs * input.col(k);
  }
  // (2.17) backward from x_u[+inf], the steady state for the last input (I - A_u is invertible).
  if (nu > 0) {
    const Eigen::MatrixXd i_minus_a = Eigen::MatrixXd::Identity(nu, nu) - split->a2;
    xu.col(samples - 1) = i_minus_a.partialPivLu().solve(bu * input.col(samples - 1));
    const Eigen::PartialPivLU<Eigen::MatrixXd> a_u(split->a2);
    for (Eigen::Index k = samples - 1; k > 0; --k)
      xu.col(k - 1) = a_u.solve(xu.col(k) - bu * input.col(k - 1));
  }
  out.state.topRows(ns) = xs;
  out.state.bottomRows(nu) = xu;
  out.state = split->t * out.state;
  out.output = discrete.C * out.state + discrete.D * input;  // (2.15)
  out.unstable_states = nu;
  return out;
}

}  // namespace servotune::lti
