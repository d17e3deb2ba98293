// The native interior-point backend (native_ipm.h).
//
// Problem (the primal) and its dual:
//   minimise c'x  s.t.  G x + s = h,  s in K          maximise -h'z  s.t.  G'z + c = 0,  z in K,
// K = R_+^{m_l} x (Q^3)^{m_c} (self-dual), Q^3 = {(t, u) : t >= |u|}. A modulus cone |a + A x| <= b
// + g'x is the slack s = (b + g'x, Re(a + A x), Im(a + A x)) in Q^3, so its rows of G are (-g', -Re
// A, -Im A) and its entries of h are (b, Re a, Im a).
//
// Method: the homogeneous self-dual embedding of CVXOPT's conelp (Vandenberghe, "The CVXOPT linear
// and quadratic cone program solvers", 2010, section 7) and ECOS (Domahidi, Chu, Boyd, ECC 2013):
//   G'z + c tau = 0,   G x + s - h tau = 0,   c'x + h'z + kappa = 0,   s, z in K,  tau, kappa >= 0,
// solved by Mehrotra's predictor-corrector with Nesterov-Todd scaling. The iterates stay bounded;
// when tau -> 0 the limit is a certificate of primal infeasibility (h'z < 0) or of dual
// infeasibility (c'x < 0), which is how infeasible and unbounded problems are recognised, not by an
// iteration limit.
//
// Linear algebra: every Newton system reduces to the normal equations (G' W^-2 G) dx = r. With few
// variables (n) and many cones (m) the n x n Schur complement is formed as a sum of per-cone rank-3
// terms, (W^-1 G)'(W^-1 G), one symmetric rank update (SYRK) per chunk of cones; G is processed
// chunk by chunk (a real copy in chunk order is kept up to kMaxCopiedEntries, else the rows are
// converted from the problem's complex blocks on the fly), so each pass touches a chunk of G while
// it is in cache. Dense Eigen LLT when n is small; CHOLMOD (of A A' with A = (W^-1 G)') when n is
// large and G is sparse.
//
// Accuracy near the solution (W^-2 grows like 1/mu there): the slack step ds comes from the primal
// equation, not from W^2 dz; right-hand sides s + (small) are split so that W^-2 s = z is used
// exactly; and refinement works on corrections (see CompleteSolve). With these the default 1e-9
// tolerances are reached; without them the residuals stalled near 1e-7.
//
// Free variables: every x is free, and G may be rank deficient (a variable that no constraint
// touches, or dependent columns), which makes G' W^-2 G singular. As ECOS does for its KKT system
// we factor a slightly regularised matrix (Jacobi-scaled S + delta I, delta = 1e-13) and recover
// the solution of the unregularised system by iterative refinement, whose residual r - G'W^-2 G dx
// is computed from G itself (not from the formed S), so refinement also removes the rounding error
// of forming S. A column of G that is exactly zero with c_i != 0 is an unbounded direction and is
// reported as such before any iteration.
//
// Files: constraint_matrix.h (the chunks of G), cone_algebra (NT scaling, Jordan algebra),
// normal_equations (dense LLT, CHOLMOD), native_solver.h and native_steps.cc (the solver's
// state and steps); this file holds the iteration, NativeSolver::Run.
#include "conic/native_ipm.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "conic/native_solver.h"

namespace servotune::conic::internal {
void NativeSolver::Run(Solution* solution, Summary* summary) {
  solve_start_ = Clock::now();
  ChooseNormalEquations();
  if (!StartingPoint(summary, solution)) return;

  const VectorXd& h = G_.h();
  const VectorXd& e = G_.identity();
  const double degree = G_.num_linear() + G_.num_cones();  // of K; +1 for (tau, kappa)
  const double resx0 = std::max(1.0, c_.norm());
  const double resz0 = std::max(1.0, h.norm());
  const double feastol = options_.feasibility_tolerance;
  const int N = G_.num_rows();

  VectorXd ds(N), dz(N), ds_scaled(N), dz_scaled(N), ds_affine(N), dz_affine(N), q(N), tmp(N);
  MatrixXd x12(n_, 2), z12(N, 2), gx12(N, 2), gx3(N, 1), r1(n_, 2), x3(n_, 1), z3(N, 1), r1c(n_, 1),
      r2c(N, 1), u(N, 1);
  double step = 0.0, sigma = 0.0;

  for (int iteration = 0;; ++iteration) {
    iterations_ = iteration;
    if (!ComputeScaling(G_, it_.s, it_.z, &w_)) {
      Stall("numerical failure: an iterate left the interior of the cone at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    ResidualAndSchurPass(/*with_schur=*/true);

    // Residuals of the embedding: r_x = G'z + c tau, r_z = s + G x - h tau, r_tau = kappa + c'x +
    // h'z.
    rx_ = gtz_ + it_.tau * c_;
    rz_ = it_.s + gx_ - it_.tau * h;
    const double cx = c_.dot(it_.x), hz = h.dot(it_.z);
    const double rt = it_.kappa + cx + hz;
    const double sz = it_.s.dot(it_.z);
    const double pcost = cx / it_.tau, dcost = -hz / it_.tau;
    const double gap = sz / (it_.tau * it_.tau);
    const double relgap = gap / std::max(1.0, std::min(std::abs(pcost), std::abs(dcost)));
    pres_ = rz_.norm() / it_.tau / resz0;
    dres_ = rx_.norm() / it_.tau / resx0;
    gap_ = relgap;
    LogRow(iteration, pcost, dcost, gap, pres_, dres_, step, sigma);
    const double merit =
        std::max({pres_ / feastol, dres_ / feastol, relgap / options_.gap_tolerance});
    if (merit < best_merit_) {
      best_merit_ = merit;
      best_ = it_;
      best_pres_ = pres_;
      best_dres_ = dres_;
      best_gap_ = relgap;
    } else if (merit > 1e3 * best_merit_ && best_merit_ < 1e3) {
      // Near the solution the residuals grew by orders of magnitude: rounding has taken over.
      Stall("numerical failure: the residuals grew at iteration " + std::to_string(iteration),
            solution, summary);
      return;
    }

    if (pres_ <= feastol && dres_ <= feastol && relgap <= options_.gap_tolerance) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "converged: primal residual %.1e, dual residual %.1e, relative gap %.1e", pres_,
                    dres_, relgap);
      Finish(Termination::kConverged, message, solution, summary);
      return;
    }
    // Certificates (CVXOPT conelp): z / (-h'z) with |G'z| small is a Farkas certificate;
    // x / (-c'x) with |G x + s| small is an unbounded direction.
    if (hz < 0.0 && gtz_.norm() / resx0 / (-hz) <= feastol) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "infeasible: certificate y with h'y = -1, |G'y| = %.1e", gtz_.norm() / (-hz));
      Finish(Termination::kInfeasible, message, solution, summary);
      return;
    }
    if (cx < 0.0 && (gx_ + it_.s).norm() / resz0 / (-cx) <= feastol) {
      char message[160];
      std::snprintf(message, sizeof(message),
                    "unbounded: direction d with c'd = -1, |G d + s| = %.1e",
                    (gx_ + it_.s).norm() / (-cx));
      Finish(Termination::kUnbounded, message, solution, summary);
      return;
    }
    if (iteration >= options_.max_iterations) {
      Finish(Termination::kIterationLimit,
             "iteration limit " + std::to_string(options_.max_iterations) + " reached", solution,
             summary);
      return;
    }
    if (options_.time_limit_s > 0.0 && SecondsSince(solve_start_) > options_.time_limit_s) {
      char message[96];
      std::snprintf(message, sizeof(message), "time limit of %g s reached", options_.time_limit_s);
      Finish(Termination::kTimeLimit, message, solution, summary);
      return;
    }
    if (!normal_->Factor()) {
      Stall("numerical failure: the normal equations could not be factored", solution, summary);
      return;
    }

    // (x1, z1): [0 G'; G -W^2] [x1; z1] = [-c; h]; (x2, z2): the affine predictor with
    // r1 = -r_x, r2 = -G x + tau h.
    r1.col(0) = -c_;
    r1.col(1) = -rx_;
    x12 = r1 + schur_rhs_;
    normal_->Solve(&x12);
    CompleteSolve(r1, r2_, Eigen::Vector2d(0.0, 1.0), &x12, &z12, &gx12);
    const auto x1 = x12.col(0);
    const auto z1 = z12.col(0);
    // c'dx + h'dz + dkappa = -(1 - sigma) r_tau with tau dkappa + kappa dtau = d_kappa gives
    //   dtau = (-(1 - sigma) r_tau - c'x2 - h'z2 - d_kappa / tau) / (c'x1 + h'z1 - kappa / tau).
    const double denominator = c_.dot(x1) + h.dot(z1) - it_.kappa / it_.tau;

    // Predictor: d_s = -lambda o lambda (so lambda \ d_s = -lambda), d_kappa = -tau kappa.
    const double dtau_a = (-rt - c_.dot(x12.col(1)) - h.dot(z12.col(1)) + it_.kappa) / denominator;
    dz_affine = z12.col(1) + dtau_a * z1;
    // ds from the linearised primal equation G dx + ds - h dtau = -r_z (see the corrector).
    ds_affine = -rz_ - gx12.col(1) - dtau_a * gx12.col(0) + dtau_a * h;
    Scale(G_, w_, ScalingPower::kW, dz_affine, &dz_scaled);         // W dz
    Scale(G_, w_, ScalingPower::kWInverse, ds_affine, &ds_scaled);  // W^-1 ds
    const double dkappa_a = -it_.kappa - it_.kappa * dtau_a / it_.tau;
    const double t_affine = std::max({0.0, InverseStepToBoundary(G_, w_, ds_scaled),
                                      InverseStepToBoundary(G_, w_, dz_scaled), -dtau_a / it_.tau,
                                      -dkappa_a / it_.kappa});
    const double step_affine = t_affine > 0.0 ? std::min(1.0, 1.0 / t_affine) : 1.0;
    sigma = std::pow(1.0 - step_affine, kSigmaExponent);
    // Once the gap is below its tolerance, only the residuals need to shrink: keep mu from
    // collapsing (the normal equations lose accuracy like 1/mu^2 as mu -> 0), i.e. centre more.
    if (relgap < options_.gap_tolerance) {
      sigma =
          std::max(sigma, std::min(0.9, 0.1 * options_.gap_tolerance / std::max(relgap, 1e-300)));
    }
    const double mu = (sz + it_.tau * it_.kappa) / (degree + 1.0);

    // Corrector: d_s = -lambda o lambda - (W^-1 ds_a) o (W dz_a) + sigma mu e,
    //            d_kappa = -tau kappa - dtau_a dkappa_a + sigma mu.
    // lambda \ d_s = -lambda + q with q = lambda \ (sigma mu e - (W^-1 ds_a) o (W dz_a)), so
    // r2 = -(1 - sigma) r_z - W (lambda \ d_s) = s - (1 - sigma) r_z - W q.
    JordanProduct(G_, ds_scaled, dz_scaled, &tmp);
    tmp = sigma * mu * e - tmp;
    JordanDivide(G_, w_, tmp, &q);
    const double dkappa_target = -it_.tau * it_.kappa - dtau_a * dkappa_a + sigma * mu;
    Scale(G_, w_, ScalingPower::kW, q, &tmp);  // W q
    r2c.col(0) = -(1.0 - sigma) * rz_ - tmp;
    r1c.col(0) = -(1.0 - sigma) * rx_;
    Scale(G_, w_, ScalingPower::kWInverseSquared, r2c.col(0), &tmp);
    u.col(0) = tmp;
    MultiplyGt(u, &x3);
    x3.col(0) += r1c.col(0) + gtz_;  // + G'W^-2 s = G'z
    normal_->Solve(&x3);
    CompleteSolve(r1c, r2c, VectorXd::Ones(1), &x3, &z3, &gx3);
    const double dtau =
        (-(1.0 - sigma) * rt - c_.dot(x3.col(0)) - h.dot(z3.col(0)) - dkappa_target / it_.tau) /
        denominator;
    const VectorXd dx = x3.col(0) + dtau * x1;
    dz = z3.col(0) + dtau * z1;
    // ds from the linearised primal equation G dx + ds - h dtau = -(1 - sigma) r_z. It equals
    // W (lambda \ d_s) - W^2 dz, but evaluating that form multiplies W^2 by W^-2 (inside dz), whose
    // rounding error grows like cond(W)^2 near the solution; this form keeps the primal residual
    // exact.
    ds = -(1.0 - sigma) * rz_ - gx3.col(0) - dtau * gx12.col(0) + dtau * h;
    Scale(G_, w_, ScalingPower::kWInverse, ds, &ds_scaled);
    const double dkappa = (dkappa_target - it_.kappa * dtau) / it_.tau;
    Scale(G_, w_, ScalingPower::kW, dz, &dz_scaled);
    const double t =
        std::max({0.0, InverseStepToBoundary(G_, w_, ds_scaled),
                  InverseStepToBoundary(G_, w_, dz_scaled), -dtau / it_.tau, -dkappa / it_.kappa});
    step = t > 0.0 ? std::min(1.0, kStepFraction / t) : 1.0;
    if (!std::isfinite(step) || !std::isfinite(dtau) || !dx.allFinite()) {
      Stall("numerical failure: the Newton direction is not finite at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    if (step < 1e-8) {
      Stall("numerical failure: no progress (step " + std::to_string(step) + ") at iteration " +
                std::to_string(iteration),
            solution, summary);
      return;
    }
    it_.x += step * dx;
    it_.s += step * ds;
    it_.z += step * dz;
    it_.tau += step * dtau;
    it_.kappa += step * dkappa;
  }
}

void SolveNative(const Options& options, const Problem& problem, Solution* solution,
                 Summary* summary) {
  const Clock::time_point start = Clock::now();
  NativeSolver solver(options, problem);
  summary->setup_time_s += SecondsSince(start);
  const Clock::time_point solve_start = Clock::now();
  solver.Run(solution, summary);
  summary->solve_time_s = SecondsSince(solve_start);
}

}  // namespace servotune::conic::internal
