#include "multiplicative.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "servotune/sdk/lti/invariant_subspace.h"
#include "servotune/sdk/lti/stable_inversion.h"
#include "servotune/sdk/text.h"

namespace servotune::multirate_ff {
namespace {

std::string ZeroText(std::complex<double> z) {
  if (z.imag() == 0.0) return Format("%.6g", z.real());
  return Format("%.6g", z.real()) + (z.imag() < 0 ? " - " : " + ") +
         Format("%.6g", std::abs(z.imag())) + "j";
}

}  // namespace

StatusOr<FeedforwardLaw> MultiplicativeLaw(const Model& model, double delta,
                                           const std::vector<int>& modes, ZeroGroup single_rate,
                                           const DiscreteZeros& zeros, const std::string& field) {
  const int n = model.states();
  const std::vector<int> states = model.ModeStates(modes);
  const int nu = static_cast<int>(states.size());
  const bool intrinsic = single_rate == ZeroGroup::kIntrinsic;
  const char* group = intrinsic ? "intrinsic" : "discretization";
  int count = 0;
  for (bool z : zeros.intrinsic) count += z == intrinsic;
  if (count != n - nu)
    return InvalidArgument(field + ".single_rate_zeros",
                           std::string(group) + ": G~_d has " + std::to_string(count) + " " +
                               group + " zeros, G_sr needs n - nu = " + std::to_string(n - nu));
  // V: the chosen modes' states (the modal A_d is block diagonal, so they are A~-invariant).
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(n, nu);
  for (int c = 0; c < nu; ++c) v(states[c], c) = 1.0;
  // V_x: the A_x-invariant subspace of the zeros that go to G_sr.
  auto v_cross = lti::InvariantSubspace(zeros.a_cross, [&](std::complex<double> z) {
    return zeros.intrinsic[zeros.Nearest(z)] == intrinsic;
  });
  if (!v_cross.ok()) return v_cross.status().WithFieldPrefix(field + ".single_rate_zeros");
  Eigen::MatrixXd s(n, n);
  s << v, *v_cross;
  const Eigen::JacobiSVD<Eigen::MatrixXd> s_svd(s);
  if (!(s_svd.singularValues()[n - 1] > 1e-10 * s_svd.singularValues()[0]))
    return InvalidArgument(field + ".modes",
                           "the chosen poles and zeros do not decompose G~_d: "
                           "V and V_x are not complementary");
  const Eigen::MatrixXd s_inverse = s.partialPivLu().inverse();
  const lti::StateSpace& g = zeros.shifted;
  const Eigen::MatrixXd a = s_inverse * g.A * s, b = s_inverse * g.B, c = g.C * s;
  const Eigen::MatrixXd d_inverse = g.D.inverse();
  // (2.93): A = [[A_mr, B_mr C_sr], [0, A_sr]], B = [B_mr D; B_sr], C = [C_mr, C_sr].
  lti::StateSpace g_mr, g_sr;
  g_mr.A = a.topLeftCorner(nu, nu);
  g_mr.B = b.topRows(nu) * d_inverse;
  g_mr.C = c.leftCols(nu);
  g_mr.D = Eigen::MatrixXd::Identity(1, 1);
  g_mr.sample_time_s = delta;
  g_sr.A = a.bottomRightCorner(n - nu, n - nu);
  g_sr.B = b.bottomRows(n - nu);
  g_sr.C = c.rightCols(n - nu);
  g_sr.D = g.D;
  g_sr.sample_time_s = delta;
  // (2.94)-(2.95): the nu-sample lifted G_mr, inverted for its state.
  auto lifted = lti::Lift(g_mr, nu);
  if (!lifted.ok()) return lifted.status();
  Eigen::FullPivLU<Eigen::MatrixXd> b_lifted(lifted->B);
  if (!b_lifted.isInvertible())
    return InvalidArgument("sample_time_s", "the lifted input matrix of G_mr is singular");
  const Eigen::MatrixXd p = s_inverse.topRows(nu);  // x_mr = T_nu T_ms T_mu x_mod
  auto inverse = lti::Inverse(g_sr);                // (2.97)
  if (!inverse.ok()) return inverse.status();
  FeedforwardLaw law;
  law.kind = "multiplicative";
  law.frame_samples = nu;
  law.next = b_lifted.solve(p);
  law.now = -b_lifted.solve(lifted->A * p);
  law.filter = *inverse;
  law.tracked = p;
  law.controller_poles = Eigen::EigenSolver<Eigen::MatrixXd>(inverse->A, false).eigenvalues();
  for (Eigen::Index i = 0; i < law.controller_poles.size(); ++i) {
    if (std::abs(law.controller_poles[i]) > 1.0 + 1e-9)
      return InvalidArgument(
          field + ".single_rate_zeros",
          std::string(group) +
              ": G_sr^-1 (2.97) would have the pole z = " + ZeroText(law.controller_poles[i]) +
              " outside the unit circle and diverge when run forward; assign that zero to the " +
              "multirate part G_mr");
  }
  // (2.98)-(2.99): D*_mr = I - C_mr A_mr^-1 B_mr; zero when G_mr keeps the shift zero z = 0.
  law.d_star_mr = (Eigen::MatrixXd::Identity(1, 1) - g_mr.C * g_mr.A.partialPivLu().solve(g_mr.B))
                      .cwiseAbs()
                      .maxCoeff();
  std::string mode_text;
  for (size_t i = 0; i < modes.size(); ++i) mode_text += (i ? ", " : "") + std::to_string(modes[i]);
  law.description = "G_mr: poles of modes {" + mode_text + "}, G_sr: the " + group +
                    " zeros of G~_d; N = " + std::to_string(nu) + " (2.95-2.97)";
  if (law.d_star_mr > 1e-8) {
    law.warnings.push_back("D*_mr = " + Format("%.6g", law.d_star_mr) +
                           " is not 0 (2.98-2.99): G_sr holds the shift zero z = 0, so x_mr is "
                           "tracked every N samples but the output is not");
  }
  return law;
}

}  // namespace servotune::multirate_ff
