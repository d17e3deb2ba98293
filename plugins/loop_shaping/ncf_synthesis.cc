#include "ncf_synthesis.h"

#include <cmath>

#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/text.h"

namespace servotune::loop_shaping {

StatusOr<lti::StateSpace> NcfSynthesis(const lti::StateSpace& shaped_plant,
                                       const NcfOptions& options, NcfSummary* summary) {
  const Clock::time_point start = Clock::now();
  if (Status s = shaped_plant.Validate("shaped_plant"); !s.ok()) return s;
  if (shaped_plant.discrete())
    return InvalidArgument("shaped_plant.sample_time_s", "the synthesis is continuous-time");
  if (!(options.gamma_factor > 1.0) || !std::isfinite(options.gamma_factor))
    return InvalidArgument("gamma_factor", Format("%g is not > 1", options.gamma_factor));
  const lti::StateSpace p = options.balance ? lti::BalanceStates(shaped_plant).model : shaped_plant;
  const Eigen::Index n = p.states(), m = p.inputs(), q = p.outputs();
  const Eigen::MatrixXd& a = p.A;
  const Eigen::MatrixXd& b = p.B;
  const Eigen::MatrixXd& c = p.C;
  const Eigen::MatrixXd& d = p.D;
  const Eigen::LLT<Eigen::MatrixXd> r(Eigen::MatrixXd::Identity(m, m) + d.transpose() * d);
  const Eigen::LLT<Eigen::MatrixXd> s(Eigen::MatrixXd::Identity(q, q) + d * d.transpose());
  const Eigen::MatrixXd a_r = a - b * r.solve(d.transpose() * c);
  const Eigen::MatrixXd g_x = b * r.solve(b.transpose());  // B R^-1 B^T
  const Eigen::MatrixXd q_x = c.transpose() * s.solve(c);  // C^T S^-1 C
  const Eigen::MatrixXd g_sym = 0.5 * (g_x + g_x.transpose()),
                        q_sym = 0.5 * (q_x + q_x.transpose());

  StatusOr<Eigen::MatrixXd> x =
      riccati::SolveCare(a_r, g_sym, q_sym, options.care, &summary->control);
  if (!x.ok())
    return Status(StatusCode::kFailed, "control Riccati equation: " + x.status().message());
  StatusOr<Eigen::MatrixXd> z =
      riccati::SolveCare(a_r.transpose(), q_sym, g_sym, options.care, &summary->filter);
  if (!z.ok())
    return Status(StatusCode::kFailed, "filter Riccati equation: " + z.status().message());

  const Eigen::MatrixXd zx = (*z) * (*x);
  const double rho =
      n == 0
          ? 0.0
          : Eigen::EigenSolver<Eigen::MatrixXd>((*x) * (*z), false).eigenvalues().real().maxCoeff();
  summary->gamma_min = std::sqrt(1.0 + std::max(rho, 0.0));
  summary->gamma = options.gamma_factor * summary->gamma_min;
  const double g2 = summary->gamma * summary->gamma;
  const Eigen::MatrixXd f = -r.solve(d.transpose() * c + b.transpose() * (*x));
  Eigen::MatrixXd e = zx;
  e.diagonal().array() += 1.0 - g2;
  const Eigen::PartialPivLU<Eigen::MatrixXd> e_lu(e);
  summary->e_rcond = n == 0 ? 1.0 : e_lu.rcond();
  if (!(summary->e_rcond > 1e-14))
    return Status(StatusCode::kFailed,
                  Format("E = (1 - gamma^2) I + Z X is singular (rcond %.2e)", summary->e_rcond));
  const Eigen::MatrixXd zc = (*z) * c.transpose();
  lti::StateSpace k;
  k.B = g2 * e_lu.solve(zc);
  k.A = a + b * f + k.B * (c + d * f);
  k.C = b.transpose() * (*x);
  k.D = -d.transpose();
  summary->time_s = Seconds(start);
  return k;
}

std::string NcfSummary::FullReport() const {
  std::string r = Format(
      "NCF synthesis: gamma_min %.9g, gamma %.9g (margin 1/gamma %.4f), "
      "rcond(E) %.2e, %.2f ms\n",
      gamma_min, gamma, 1.0 / gamma, e_rcond, 1e3 * time_s);
  r += "control equation (X): " + control.BriefReport() + "\n";
  r += "filter equation (Z):  " + filter.BriefReport() + "\n";
  return r;
}

}  // namespace servotune::loop_shaping
