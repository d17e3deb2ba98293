// The steps of the native interior-point method's solver (native_solver.h): choosing the normal
// equations, the starting point, the passes over G, the Newton solves with refinement, the log and
// the end of a run. The iteration that uses them is NativeSolver::Run (native_ipm.cc).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "conic/native_solver.h"

namespace servotune::conic::internal {
bool NativeSolver::ChooseNormalEquations() {
  if (n_ > options_.dense_schur_max_variables) {
    // Count the nonzeros of G; CHOLMOD only pays off when it is sparse.
    double nonzeros = 0.0;
    for (const Chunk& chunk : G_.chunks()) {
      nonzeros += static_cast<double>((G_.Rows(chunk).array() != 0.0).count());
    }
    const double density = nonzeros / (static_cast<double>(G_.num_rows()) * n_);
    if (density < 0.2) {
      if (auto sparse = MakeCholmodNormalEquations(&G_)) {
        normal_ = std::move(sparse);
        return true;
      }
    }
  }
  normal_ = MakeDenseNormalEquations(n_);
  return true;
}

void NativeSolver::MultiplyGt(const MatrixXd& u, MatrixXd* out) {
  out->setZero(n_, u.cols());
  for (const Chunk& chunk : G_.chunks()) {
    const auto rows = G_.Rows(chunk);
    out->noalias() += rows.transpose() * u.middleRows(chunk.offset, chunk.rows());
  }
}

bool NativeSolver::StartingPoint(Summary* summary, Solution* solution) {
  // CVXOPT conelp: with W = I,
  //   x0 = argmin |G x - h|  (s0 = h - G x0),   z0 = argmin |z| s.t. G'z + c = 0  (z0 = G S0^-1
  //   (-c)),
  // S0 = G'G; then s0, z0 are shifted along e into the interior of K if needed.
  normal_->Reset();
  MatrixXd rhs = MatrixXd::Zero(n_, 2);
  VectorXd column_norms = VectorXd::Zero(n_);
  for (const Chunk& chunk : G_.chunks()) {
    const auto rows = G_.Rows(chunk);
    normal_->Add(chunk, rows);
    rhs.col(0).noalias() += rows.transpose() * G_.h().segment(chunk.offset, chunk.rows());
    column_norms += rows.colwise().squaredNorm().transpose();
  }
  // A variable no constraint touches: unbounded if it has a cost (the direction -c_i e_i).
  for (int i = 0; i < n_; ++i) {
    if (column_norms[i] == 0.0 && c_[i] != 0.0) {
      solution->certificate_x = VectorXd::Zero(n_);
      solution->certificate_x[i] = -1.0 / c_[i];
      Finish(Termination::kUnbounded,
             "unbounded: variable " + std::to_string(i) +
                 " appears in no constraint and has a nonzero cost",
             solution, summary);
      return false;
    }
  }
  if (!normal_->Factor()) {
    Finish(Termination::kNumericalFailure, "the normal equations G'G could not be factored",
           solution, summary);
    return false;
  }
  rhs.col(1) = -c_;
  normal_->Solve(&rhs);
  MatrixXd gx(G_.num_rows(), 2);
  for (const Chunk& chunk : G_.chunks()) {
    gx.middleRows(chunk.offset, chunk.rows()).noalias() = G_.Rows(chunk) * rhs;
  }
  it_.x = rhs.col(0);
  it_.s = G_.h() - gx.col(0);
  it_.z = gx.col(1);
  const VectorXd& e = G_.identity();
  const double ts = DistanceOutsideCone(G_, it_.s);
  if (ts >= -1e-8 * std::max(it_.s.norm(), 1.0)) it_.s += (1.0 + ts) * e;
  const double tz = DistanceOutsideCone(G_, it_.z);
  if (tz >= -1e-8 * std::max(it_.z.norm(), 1.0)) it_.z += (1.0 + tz) * e;
  it_.tau = 1.0;
  it_.kappa = 1.0;
  return true;
}

void NativeSolver::ResidualAndSchurPass(bool with_schur) {
  gtz_.setZero(n_);
  if (with_schur) {
    normal_->Reset();
    schur_rhs_.setZero(n_, 2);
    r2_.resize(G_.num_rows(), 2);
  }
  for (const Chunk& chunk : G_.chunks()) {
    const int rows = chunk.rows();
    const auto g = G_.Rows(chunk);
    auto gx = gx_.segment(chunk.offset, rows);
    gx.noalias() = g * it_.x;
    gtz_.noalias() += g.transpose() * it_.z.segment(chunk.offset, rows);
    if (!with_schur) continue;
    auto v = chunk_rows_.topRows(rows);
    ScaleChunk(w_, chunk, ScalingPower::kWInverse, g, v);  // V = W^-1 G
    normal_->Add(chunk, v);
    // r2 of the two first systems: h (for (x1, z1)) and, for the affine predictor,
    // -r_z - W (lambda \ (-lambda o lambda)) = -r_z + s, of which only -r_z is kept here (the s
    // part maps to z exactly, see CompleteSolve).
    const auto h = G_.h().segment(chunk.offset, rows);
    auto r2 = r2_.middleRows(chunk.offset, rows);
    r2.col(0) = h;
    r2.col(1) = it_.tau * h - gx - it_.s.segment(chunk.offset, rows);
    auto u = chunk_work_.topRows(rows).leftCols(2);
    ScaleChunk(w_, chunk, ScalingPower::kWInverse, r2, u);
    schur_rhs_.noalias() += v.transpose() * u;  // G'W^-2 r2 = V'(W^-1 r2)
  }
  if (with_schur) schur_rhs_.col(1) += gtz_;  // G'W^-2 s = G'z
}

void NativeSolver::CompleteSolve(const MatrixXd& r1, const MatrixXd& r2, const VectorXd& alpha,
                                 MatrixXd* x, MatrixXd* z, MatrixXd* gx) {
  const Index k = r1.cols();
  z->resize(G_.num_rows(), k);
  gx->resize(G_.num_rows(), k);
  // Z = W^-2 (G X - R2) - z alpha', the second block row solved exactly; the first block row
  // G'Z = R1 is what the (regularised, rounded) normal equations leave a residual in.
  MatrixXd gtz = MatrixXd::Zero(n_, k);
  for (const Chunk& chunk : G_.chunks()) {
    const int rows = chunk.rows();
    const auto g = G_.Rows(chunk);
    gx->middleRows(chunk.offset, rows).noalias() = g * *x;
    auto y = chunk_work_.topRows(rows).leftCols(k);
    y = gx->middleRows(chunk.offset, rows) - r2.middleRows(chunk.offset, rows);
    auto zc = z->middleRows(chunk.offset, rows);
    ScaleChunk(w_, chunk, ScalingPower::kWInverseSquared, y, zc);
    zc.noalias() -= it_.z.segment(chunk.offset, rows) * alpha.transpose();
    gtz.noalias() += g.transpose() * zc;
  }
  MatrixXd residual = r1 - gtz;
  // Iterative refinement as corrections: dX = S^-1 E, X += dX, Z += W^-2 G dX, E -= G'W^-2 G dX.
  // Recomputing Z from scratch would round W^-2 (G X - R2) again, an error of order eps |W^-2|
  // that stops the refinement near the solution; the corrections are small, so their rounding is.
  double error = residual.cwiseAbs().maxCoeff();
  const double scale = std::max(1.0, r1.cwiseAbs().maxCoeff());
  MatrixXd correction(n_, k);
  for (int step = 0; step < kMaxRefinementSteps && error > kRefinementTolerance * scale; ++step) {
    correction = residual;
    normal_->Solve(&correction);
    MatrixXd change = MatrixXd::Zero(n_, k);
    for (const Chunk& chunk : G_.chunks()) {
      const int rows = chunk.rows();
      const auto g = G_.Rows(chunk);
      auto y = chunk_work_.topRows(rows).leftCols(k);
      y.noalias() = g * correction;
      auto dzc = chunk_work2_.topRows(rows).leftCols(k);
      ScaleChunk(w_, chunk, ScalingPower::kWInverseSquared, y, dzc);
      change.noalias() += g.transpose() * dzc;
      gx->middleRows(chunk.offset, rows) += y;
      z->middleRows(chunk.offset, rows) += dzc;
    }
    *x += correction;
    residual -= change;
    const double new_error = residual.cwiseAbs().maxCoeff();
    if (!(new_error < 0.5 * error)) break;  // no longer converging
    error = new_error;
  }
}

void NativeSolver::LogRow(int iteration, double pcost, double dcost, double gap, double pres,
                          double dres, double step, double sigma) {
  if (!options_.log_iterations) return;
  if (log_.empty()) {
    log_ =
        "iter        pcost         dcost      gap     pres     dres  kap/tau   step  sigma  "
        "time[s]\n";
  }
  char line[200];
  std::snprintf(line, sizeof(line),
                "%4d  %+.6e  %+.6e  %7.1e  %7.1e  %7.1e  %7.1e  %5.3f  %5.3f  %7.2e\n", iteration,
                pcost, dcost, gap, pres, dres, it_.kappa / it_.tau, step, sigma,
                SecondsSince(solve_start_));
  log_ += line;
}

void NativeSolver::Finish(Termination termination, const std::string& message, Solution* solution,
                          Summary* summary) {
  summary->termination = termination;
  summary->message = message;
  summary->iterations = iterations_;
  summary->primal_residual = pres_;
  summary->dual_residual = dres_;
  summary->gap = gap_;
  summary->full_log = log_;
  if (normal_ != nullptr) summary->linear_solver = normal_->name();
  const int ml = G_.num_linear();
  solution->z_linear.resize(ml);
  solution->z_cones.resize(G_.num_cones(), 3);
  VectorXd x = VectorXd::Zero(n_);
  VectorXd z = VectorXd::Zero(G_.num_rows());
  double objective = 0.0;
  switch (termination) {
    case Termination::kInfeasible: {
      // Farkas certificate y = z / (-h'z): G'y ~ 0, y in K, h'y = -1.
      z = it_.z / (-G_.h().dot(it_.z));
      objective = std::numeric_limits<double>::infinity();
      break;
    }
    case Termination::kUnbounded: {
      if (solution->certificate_x.size() != n_) {
        solution->certificate_x = it_.x / (-c_.dot(it_.x));  // c'd = -1, -G d in K
      }
      objective = -std::numeric_limits<double>::infinity();
      break;
    }
    case Termination::kInvalidProblem:
      break;
    default:
      if (it_.x.size() == n_ && it_.tau > 0.0) {
        x = it_.x / it_.tau;
        z = it_.z / it_.tau;
        objective = c_.dot(x);
      }
      break;
  }
  if (termination != Termination::kUnbounded) solution->certificate_x.resize(0);
  solution->x = x;
  solution->objective = objective;
  summary->objective = objective;
  solution->z_linear = z.head(ml);
  for (const Chunk& chunk : G_.chunks()) {
    if (chunk.cone == nullptr) continue;
    for (int k = 0; k < 3; ++k) {
      solution->z_cones.col(k).segment(chunk.first, chunk.size) = Component(z, chunk, k).matrix();
    }
  }
}

void NativeSolver::Stall(const std::string& why, Solution* solution, Summary* summary) {
  if (best_merit_ < std::numeric_limits<double>::infinity()) {
    it_ = best_;
    pres_ = best_pres_;
    dres_ = best_dres_;
    gap_ = best_gap_;
  }
  char message[320];
  std::snprintf(message, sizeof(message),
                "%s; stopped at the best iterate: primal residual %.1e, dual residual %.1e, "
                "relative gap %.1e (tolerances %.0e, %.0e)",
                why.c_str(), pres_, dres_, gap_, options_.feasibility_tolerance,
                options_.gap_tolerance);
  Finish(best_merit_ <= 1.0 ? Termination::kConverged : Termination::kNumericalFailure, message,
         solution, summary);
}

}  // namespace servotune::conic::internal
