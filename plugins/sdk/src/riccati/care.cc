#include "servotune/sdk/riccati/care.h"

#include <cmath>
#include <limits>

#include "core/report_text.h"
#include "servotune/sdk/riccati/lyapunov.h"
#include "servotune/sdk/riccati/ordered_schur.h"

namespace servotune::riccati {

using internal::Clock;
using internal::Format;
using internal::Seconds;

bool CareOptions::IsValid(std::string* error) const {
  if (max_refinement_steps < 0) {
    *error = "max_refinement_steps: " + std::to_string(max_refinement_steps) + " is negative";
    return false;
  }
  if (!(refinement_tolerance >= 0.0) || !std::isfinite(refinement_tolerance)) {
    *error = "refinement_tolerance: must be finite and >= 0";
    return false;
  }
  return true;
}

double CareRelativeResidual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g,
                            const Eigen::MatrixXd& q, const Eigen::MatrixXd& x) {
  const Eigen::MatrixXd atx = a.transpose() * x, xa = x * a, xgx = x * g * x;
  const double scale = atx.norm() + xa.norm() + xgx.norm() + q.norm();
  if (scale == 0.0) return 0.0;
  return (atx + xa - xgx + q).norm() / scale;
}

namespace {

Status CheckInputs(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g, const Eigen::MatrixXd& q) {
  const Eigen::Index n = a.rows();
  if (a.cols() != n) return InvalidArgument("A", "is not square");
  if (g.rows() != n || g.cols() != n) return InvalidArgument("G", "is not the size of A");
  if (q.rows() != n || q.cols() != n) return InvalidArgument("Q", "is not the size of A");
  if (!a.allFinite()) return InvalidArgument("A", "has a non-finite entry");
  if (!g.allFinite()) return InvalidArgument("G", "has a non-finite entry");
  if (!q.allFinite()) return InvalidArgument("Q", "has a non-finite entry");
  if ((g - g.transpose()).norm() > 1e-12 * g.norm())
    return InvalidArgument("G", "is not symmetric");
  if ((q - q.transpose()).norm() > 1e-12 * q.norm())
    return InvalidArgument("Q", "is not symmetric");
  return {};
}

double Abscissa(const Eigen::MatrixXd& m) {
  if (m.rows() == 0) return -std::numeric_limits<double>::infinity();
  return Eigen::EigenSolver<Eigen::MatrixXd>(m, false).eigenvalues().real().maxCoeff();
}

// The stabilising solution of the (scaled) equation from the stable Schur vectors of H.
StatusOr<Eigen::MatrixXd> SchurSolution(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g,
                                        const Eigen::MatrixXd& q, CareSummary* summary) {
  const Eigen::Index n = a.rows();
  Eigen::MatrixXd h(2 * n, 2 * n);
  h << a, -g, -q, -a.transpose();
  StatusOr<OrderedSchur> schur = OrderedRealSchur(h, SchurRegion::kOpenLeftHalfPlane);
  if (!schur.ok()) return schur.status();
  summary->hamiltonian_axis_distance =
      schur->eigenvalues.real().cwiseAbs().minCoeff() / std::max(h.norm(), 1e-300);
  if (schur->selected != n)
    return Status(StatusCode::kFailed,
                  Format("the Hamiltonian has %d eigenvalues in the open left half plane, not %d: "
                         "no stabilising solution (a mode on the imaginary axis that G cannot "
                         "reach or Q does not see)",
                         schur->selected, static_cast<int>(n)));
  const Eigen::MatrixXd u11 = schur->u.topLeftCorner(n, n), u21 = schur->u.bottomLeftCorner(n, n);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(u11.transpose());
  summary->u11_rcond = lu.rcond();
  if (!(summary->u11_rcond > 1e3 * std::numeric_limits<double>::epsilon()))
    return Status(StatusCode::kFailed,
                  Format("U11 is singular to working precision (rcond %.3g)", summary->u11_rcond));
  const Eigen::MatrixXd x = lu.solve(u21.transpose()).transpose();  // X = U21 U11^-1
  summary->symmetry_error = (x - x.transpose()).norm() / std::max(x.norm(), 1e-300);
  return Eigen::MatrixXd(0.5 * (x + x.transpose()));
}

// Kleinman's Newton step from X_k: (A - G X_k)^T X + X (A - G X_k) + Q + X_k G X_k = 0.
void Refine(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g, const Eigen::MatrixXd& q,
            const CareOptions& options, Eigen::MatrixXd* x, CareSummary* summary) {
  double residual = CareRelativeResidual(a, g, q, *x);
  while (summary->refinement_steps < options.max_refinement_steps &&
         residual > options.refinement_tolerance) {
    StatusOr<Eigen::MatrixXd> next = SolveLyapunov(a - g * (*x), q + (*x) * g * (*x));
    if (!next.ok()) break;
    const double next_residual = CareRelativeResidual(a, g, q, *next);
    if (!(next_residual < residual)) break;  // no longer improving: keep the better one
    *x = *next;
    residual = next_residual;
    ++summary->refinement_steps;
  }
}

}  // namespace

StatusOr<Eigen::MatrixXd> SolveCare(const Eigen::MatrixXd& a, const Eigen::MatrixXd& g,
                                    const Eigen::MatrixXd& q, const CareOptions& options,
                                    CareSummary* summary) {
  CareSummary local;
  CareSummary* s = summary != nullptr ? summary : &local;
  *s = CareSummary{};
  const Clock::time_point start = Clock::now();
  std::string why;
  Status status = CheckInputs(a, g, q);
  if (status.ok() && !options.IsValid(&why)) status = InvalidArgument("options", why);
  if (!status.ok()) {
    s->termination = "invalid_problem";
    s->message = status.message();
    return status;
  }
  s->n = static_cast<int>(a.rows());
  const double g_norm = g.cwiseAbs().colwise().sum().maxCoeff();  // ||G||_1
  const double q_norm = q.cwiseAbs().colwise().sum().maxCoeff();
  s->scaling = options.scale && g_norm > 0.0 && q_norm > 0.0 ? std::sqrt(q_norm / g_norm) : 1.0;
  StatusOr<Eigen::MatrixXd> scaled = SchurSolution(a, s->scaling * g, q / s->scaling, s);
  if (!scaled.ok()) {
    s->termination = "numerical_failure";
    s->message = scaled.status().message();
    s->solve_time_s = Seconds(start);
    return Status(StatusCode::kFailed, scaled.status().message());
  }
  Eigen::MatrixXd x = s->scaling * (*scaled);
  s->residual_before_refinement = CareRelativeResidual(a, g, q, x);
  Refine(a, g, q, options, &x, s);
  s->relative_residual = CareRelativeResidual(a, g, q, x);
  s->closed_loop_abscissa = Abscissa(a - g * x);
  s->solve_time_s = Seconds(start);
  if (!(s->closed_loop_abscissa < 0.0)) {
    s->termination = "numerical_failure";
    s->message = Format("A - G X has an eigenvalue with real part %.3g >= 0: X is not stabilising",
                        s->closed_loop_abscissa);
    return Status(StatusCode::kFailed, s->message);
  }
  s->converged = true;
  s->termination = "converged";
  s->message = "stabilising solution found";
  return x;
}

std::string CareSummary::BriefReport() const {
  return Format(
      "CARE n=%d %s: relative residual %.2e (Schur %.2e, %d Newton steps), "
      "max Re eig(A - G X) %.3g, %.3f ms",
      n, termination.c_str(), relative_residual, residual_before_refinement, refinement_steps,
      closed_loop_abscissa, 1e3 * solve_time_s);
}

std::string CareSummary::FullReport() const {
  std::string r = "Continuous algebraic Riccati equation A'X + XA - XGX + Q = 0 (Schur method)\n";
  r += Format("  %-34s %d\n", "order n", n);
  r += Format("  %-34s %s (%s)\n", "termination", termination.c_str(), message.c_str());
  r += Format("  %-34s %.3e\n", "relative residual", relative_residual);
  r += Format("  %-34s %.3e\n", "residual of the Schur solution", residual_before_refinement);
  r += Format("  %-34s %d\n", "Newton refinement steps", refinement_steps);
  r += Format("  %-34s %.3e\n", "symmetry error of U21 U11^-1", symmetry_error);
  r += Format("  %-34s %.3e\n", "rcond(U11)", u11_rcond);
  r += Format("  %-34s %.3e\n", "min |Re eig(H)| / ||H||_F", hamiltonian_axis_distance);
  r += Format("  %-34s %.6g\n", "max Re eig(A - G X)", closed_loop_abscissa);
  r += Format("  %-34s %.6g\n", "scaling sigma", scaling);
  r += Format("  %-34s %.3f ms\n", "time", 1e3 * solve_time_s);
  return r;
}

}  // namespace servotune::riccati
