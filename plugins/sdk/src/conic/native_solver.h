// The native interior-point method's solver (native_ipm.cc: the method and Run, the iteration;
// native_steps.cc: the starting point, the passes over G, the Newton solves, the end of a run).
// Internal to the sdk.
#pragma once

#include <Eigen/Dense>
#include <chrono>
#include <limits>
#include <memory>
#include <string>

#include "conic/cone_algebra.h"
#include "conic/constraint_matrix.h"
#include "conic/normal_equations.h"
#include "servotune/sdk/conic/solver.h"

namespace servotune::conic::internal {

using Clock = std::chrono::steady_clock;

inline double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

struct Iterate {
  Eigen::VectorXd x, s, z;
  double tau = 1.0, kappa = 1.0;
};

// Tolerances and constants of the method (CVXOPT conelp values where it has one).
constexpr double kStepFraction = 0.99;  // of the step to the boundary (CVXOPT STEP)
constexpr int kSigmaExponent = 3;       // sigma = (1 - alpha_affine)^3 (CVXOPT EXPON)
constexpr int kMaxRefinementSteps = 4;  // iterative refinement of each normal-equations solve
constexpr double kRefinementTolerance = 1e-14;
constexpr double kMaxCopiedEntries = 6e7;  // a real copy of G up to 480 MB (ConstraintMatrix)

class NativeSolver {
 public:
  NativeSolver(const Options& options, const Problem& problem)
      : options_(options),
        problem_(problem),
        n_(problem.num_variables()),
        G_(problem, ChunkCones(problem.num_variables())),
        c_(problem.objective()) {
    const int rows = G_.num_rows();
    G_.KeepCopy(kMaxCopiedEntries);
    w_.Resize(G_.num_linear(), G_.num_cones(), rows);
    chunk_rows_.resize(G_.max_chunk_rows(), n_);
    chunk_work_.resize(G_.max_chunk_rows(), 4);
    chunk_work2_.resize(G_.max_chunk_rows(), 4);
    gx_.resize(rows);
    rz_.resize(rows);
  }

  void Run(Solution* solution, Summary* summary);

 private:
  // Cones per chunk: about 16k entries of G (128 kB) per chunk, in cache while a pass works on it.
  static int ChunkCones(int n) { return std::clamp(16384 / std::max(n, 1), 32, 4096); }

  bool ChooseNormalEquations();
  bool StartingPoint(Summary* summary, Solution* solution);
  // One pass over G: gx = G x, gtz = G'z, and (if with_schur) S = G'W^-2 G and
  // rhs = G'W^-2 [h, -G x + tau h] (the right-hand sides of the two first Newton systems).
  void ResidualAndSchurPass(bool with_schur);
  // Solves [0 G'; G -W^2] [X; Z] = [R1; R2 + s alpha'] given X = S_reg^-1 (R1 + G'W^-2 (R2 + s
  // alpha')) on entry, by iterative refinement with residuals computed from G. Z and GX are N x k.
  // Right-hand sides of the form R2 + alpha s (the predictor's and the corrector's are s plus small
  // terms) are passed split, because W^-2 s = z exactly: Z = W^-2 (G X - R2) - z alpha'. Evaluating
  // W^-2 (G X - R2 - alpha s) instead would amplify the rounding of that difference by |W^-2|,
  // which grows like 1/mu; this way only the small terms are.
  void CompleteSolve(const Eigen::MatrixXd& r1, const Eigen::MatrixXd& r2,
                     const Eigen::VectorXd& alpha, Eigen::MatrixXd* x, Eigen::MatrixXd* z,
                     Eigen::MatrixXd* gx);
  void MultiplyGt(const Eigen::MatrixXd& u, Eigen::MatrixXd* out);  // out = G'u (u: N x k)
  void Finish(Termination termination, const std::string& message, Solution* solution,
              Summary* summary);
  // Ends a run that cannot make progress: returns the best iterate (converged if it meets the
  // tolerances), with `why` in the message.
  void Stall(const std::string& why, Solution* solution, Summary* summary);
  void LogRow(int iteration, double pcost, double dcost, double gap, double pres, double dres,
              double step, double sigma);

  const Options& options_;
  const Problem& problem_;
  const int n_;
  ConstraintMatrix G_;
  const Eigen::VectorXd& c_;
  std::unique_ptr<NormalEquations> normal_;
  NtScaling w_;
  Iterate it_;
  // The iterate closest to the tolerances so far (by the largest of pres/tol, dres/tol, gap/tol),
  // to fall back to when the iteration stalls at the limit of the arithmetic.
  Iterate best_;
  double best_merit_ = std::numeric_limits<double>::infinity();
  double best_pres_ = 0, best_dres_ = 0, best_gap_ = 0;

  // Per-iteration vectors (sized once).
  Eigen::VectorXd gx_, rz_, gtz_, rx_;
  Eigen::MatrixXd schur_rhs_;  // n x 2: G'W^-2 h, G'W^-2 r2 of the predictor
  Eigen::MatrixXd r2_;         // N x 2: h, -r_z (the predictor's r2 less s, see CompleteSolve)
  // Chunk workspaces.
  Eigen::MatrixXd chunk_rows_, chunk_work_, chunk_work2_;

  Clock::time_point solve_start_;
  std::string log_;
  double pres_ = 0, dres_ = 0, gap_ = 0;
  int iterations_ = 0;
};

}  // namespace servotune::conic::internal
