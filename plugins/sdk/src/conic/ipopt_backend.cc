// The Ipopt backend of conic::Solve: the conic problem as a smooth NLP (nlp/solver.h).
//
// Each modulus cone |u_j| <= t_j, u_j = a_j + A_j x (complex), t_j = b_j + g_j'x, becomes
//   phi_j(x) = rho_j - t_j <= delta,   rho_j = sqrt(Re(u_j)^2 + Im(u_j)^2 + delta^2),
// a smoothed cone: convex, with d(phi_j)/dt_j = -1 everywhere, and between the cone and the cone
// shifted by delta (|u_j| <= rho_j <= t_j + delta, and |u| <= t implies rho <= t + delta). delta is
// 0.1 * feasibility_tolerance * the data scale, so the violation stays below the tolerance.
// Why not the squared form |u_j|^2 - t_j^2 <= 0 with t_j >= 0: its gradient vanishes at the apex
// u_j = 0, t_j = 0 (no constraint qualification), and Ipopt converged to such an apex that was not
// optimal (a random 5-variable, 10-cone problem, 7e-5 above the optimum); no smooth single function
// of the cone is regular at its apex, the smoothed one is regular everywhere.
// Linear rows stay as they are. Derivatives are exact (D_j = (Re A_j; Im A_j), w_j = D_j'(Re u_j,
// Im u_j)):
//   d(phi_j)/dx = w_j' / rho_j - g_j'                                                (Jacobian row)
//   sum_j mu_j hess phi_j = sum_j mu_j (D_j'D_j / rho_j - w_j w_j' / rho_j^3),
// the Hessian of the Lagrangian (the objective and the linear rows contribute nothing).
//
// Multipliers: Ipopt's Lagrangian is c'x + lambda'G x + sum_j mu_j phi_j, mu_j >= 0. The conic dual
// with slack s_j = (t_j, Re u_j, Im u_j) in Q^3 and stationarity
// c + G'z_lin - sum_j (z_t g_j + Re(A_j)' z_re + Im(A_j)' z_im) = 0 (the native backend's) is
//   z_lin = lambda,  z_j = mu_j (1, -Re u_j / rho_j, -Im u_j / rho_j),
// in Q^3 by construction (|u_j| / rho_j <= 1).
#include "conic/ipopt_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "core/report_text.h"
#include "servotune/sdk/nlp/solver.h"

namespace servotune::conic::internal {
namespace {

using ::servotune::internal::Clock;
using ::servotune::internal::Format;
using ::servotune::internal::Seconds;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The first non-finite entry of M, as "name(i, j) is not finite", or "" when all are finite.
template <typename Matrix>
std::string FirstNonFinite(const std::string& name, const Matrix& m) {
  if (m.allFinite()) return {};
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(std::abs(m(i, j)))) {
        return Format("%s(%d, %d) is not finite", name.c_str(), static_cast<int>(i),
                      static_cast<int>(j));
      }
    }
  }
  return {};
}

// "" when every number of the problem is finite, else what is wrong and where.
std::string CheckFinite(const Problem& problem) {
  if (std::string e = FirstNonFinite("objective", problem.objective()); !e.empty()) return e;
  for (const LinearBlock& block : problem.linear_blocks()) {
    const std::string prefix = "linear block '" + block.name + "': ";
    if (std::string e = FirstNonFinite(prefix + "G", block.G); !e.empty()) return e;
    if (std::string e = FirstNonFinite(prefix + "h", block.h); !e.empty()) return e;
  }
  for (const ConeBlock& block : problem.cone_blocks()) {
    const std::string prefix = "cone block '" + block.name + "': ";
    if (std::string e = FirstNonFinite(prefix + "a", block.a); !e.empty()) return e;
    if (std::string e = FirstNonFinite(prefix + "A", block.A); !e.empty()) return e;
    if (std::string e = FirstNonFinite(prefix + "b", block.b); !e.empty()) return e;
    if (std::string e = FirstNonFinite(prefix + "g", block.g); !e.empty()) return e;
  }
  return {};
}

// One cone block in real arithmetic, with the structure of its rows in the NLP.
struct SmoothConeBlock {
  const ConeBlock* block;
  Eigen::VectorXd a_re, a_im;
  Eigen::MatrixXd A_re, A_im;
  bool has_g;                // g != 0 somewhere in the block
  std::vector<int> columns;  // variables that appear in A or g (the row pattern)
  int row_offset = 0;        // first NLP row of phi_j
  int value_offset = 0;      // first Jacobian entry of the block (column-major within it)
  // Evaluated at the cached x:
  Eigen::VectorXd u_re, u_im, t, rho;
};

// The NLP of the reformulation, with u, t and rho cached for the last x.
class SmoothReformulation {
 public:
  SmoothReformulation(const Problem& problem, double delta)
      : problem_(problem), n_(problem.num_variables()), delta_(delta) {
    int row = 0;
    // Linear rows: exact per-row patterns, constant values.
    for (const LinearBlock& block : problem.linear_blocks()) {
      for (int i = 0; i < block.size(); ++i, ++row) {
        for (int c = 0; c < n_; ++c) {
          if (block.G(i, c) != 0.0) {
            pattern_.Add(row, c);
            linear_values_.push_back(block.G(i, c));
          }
        }
        upper_.push_back(block.h[i]);
        lower_.push_back(-kInf);
      }
    }
    num_linear_values_ = pattern_.size();
    for (const ConeBlock& block : problem.cone_blocks()) {
      SmoothConeBlock s;
      s.block = &block;
      s.a_re = block.a.real();
      s.a_im = block.a.imag();
      s.A_re = block.A.real();
      s.A_im = block.A.imag();
      s.has_g = !block.g.isZero(0.0);
      for (int c = 0; c < n_; ++c) {
        if (!block.g.col(c).isZero(0.0) || !block.A.col(c).isZero(0.0)) s.columns.push_back(c);
      }
      s.row_offset = row;
      s.value_offset = pattern_.size();
      for (int c : s.columns) {
        for (int j = 0; j < block.size(); ++j) pattern_.Add(row + j, c);
      }
      for (int j = 0; j < block.size(); ++j) {
        lower_.push_back(-kInf);
        upper_.push_back(delta_);  // rho_j - t_j <= delta
      }
      row += block.size();
      cones_.push_back(std::move(s));
    }
    num_rows_ = row;
  }

  int num_rows() const { return num_rows_; }
  const std::vector<SmoothConeBlock>& cones() const { return cones_; }

  nlp::Problem ToNlp() {
    nlp::Problem p;
    p.num_variables = n_;
    p.num_constraints = num_rows_;
    p.constraint_lower = Eigen::Map<const Eigen::VectorXd>(lower_.data(), num_rows_);
    p.constraint_upper = Eigen::Map<const Eigen::VectorXd>(upper_.data(), num_rows_);
    p.objective = [this](const Eigen::VectorXd& x, double* f) {
      *f = problem_.objective().dot(x);
      return true;
    };
    p.gradient = [this](const Eigen::VectorXd&, Eigen::Ref<Eigen::VectorXd> g) {
      g = problem_.objective();
      return true;
    };
    p.constraints = [this](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> c) {
      Constraints(x, c);
      return true;
    };
    p.jacobian_pattern = pattern_;
    p.sparse_jacobian = [this](const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> v) {
      Jacobian(x, v);
      return true;
    };
    p.dense_hessian = [this](const Eigen::VectorXd& x, double, const Eigen::VectorXd& lambda,
                             Eigen::MatrixXd* h) {
      Hessian(x, lambda, h);
      return true;
    };
    return p;
  }

  // u, t and rho of every cone at x (cached).
  void Evaluate(const Eigen::VectorXd& x) {
    if (have_x_ && x == x_) return;
    x_ = x;
    have_x_ = true;
    for (SmoothConeBlock& s : cones_) {
      s.u_re.noalias() = s.A_re * x;
      s.u_re += s.a_re;
      s.u_im.noalias() = s.A_im * x;
      s.u_im += s.a_im;
      s.t = s.block->b;
      if (s.has_g) s.t.noalias() += s.block->g * x;
      s.rho = (s.u_re.array().square() + s.u_im.array().square() + delta_ * delta_).sqrt();
    }
  }

 private:
  void Constraints(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> c) {
    int row = 0;
    for (const LinearBlock& block : problem_.linear_blocks()) {
      c.segment(row, block.size()).noalias() = block.G * x;
      row += block.size();
    }
    Evaluate(x);
    for (const SmoothConeBlock& s : cones_) c.segment(s.row_offset, s.block->size()) = s.rho - s.t;
  }

  void Jacobian(const Eigen::VectorXd& x, Eigen::Ref<Eigen::VectorXd> v) {
    v.head(num_linear_values_) =
        Eigen::Map<const Eigen::VectorXd>(linear_values_.data(), num_linear_values_);
    Evaluate(x);
    for (const SmoothConeBlock& s : cones_) {
      const int m = s.block->size();
      int offset = s.value_offset;
      for (int c : s.columns) {  // column-major within the block: contiguous writes
        auto column = v.segment(offset, m);
        column = (s.u_re.cwiseProduct(s.A_re.col(c)) + s.u_im.cwiseProduct(s.A_im.col(c)))
                     .cwiseQuotient(s.rho);
        if (s.has_g) column -= s.block->g.col(c);
        offset += m;
      }
    }
  }

  void Hessian(const Eigen::VectorXd& x, const Eigen::VectorXd& lambda, Eigen::MatrixXd* h) {
    Evaluate(x);
    h->setZero();
    for (const SmoothConeBlock& s : cones_) {
      const auto mu = lambda.segment(s.row_offset, s.block->size());
      const Eigen::VectorXd mu_rho = mu.cwiseQuotient(s.rho);
      weighted_.noalias() = mu_rho.asDiagonal() * s.A_re;
      h->noalias() += s.A_re.transpose() * weighted_;
      weighted_.noalias() = mu_rho.asDiagonal() * s.A_im;
      h->noalias() += s.A_im.transpose() * weighted_;
      // - W' diag(mu / rho^3) W,  W = diag(Re u) Re A + diag(Im u) Im A.
      w_.noalias() = s.u_re.asDiagonal() * s.A_re;
      w_.noalias() += s.u_im.asDiagonal() * s.A_im;
      weighted_.noalias() = mu_rho.cwiseQuotient(s.rho.cwiseAbs2()).asDiagonal() * w_;
      h->noalias() -= w_.transpose() * weighted_;
    }
  }

  const Problem& problem_;
  const int n_;
  const double delta_;
  nlp::SparsityPattern pattern_;
  std::vector<double> lower_, upper_;
  std::vector<double> linear_values_;
  int num_linear_values_ = 0;
  int num_rows_ = 0;
  std::vector<SmoothConeBlock> cones_;
  Eigen::VectorXd x_;
  bool have_x_ = false;
  Eigen::MatrixXd weighted_, w_;
};

// The scale of the data, for the relative residuals: 1 + the largest right-hand side.
double DataScale(const Problem& problem) {
  double scale = 0.0;
  for (const LinearBlock& block : problem.linear_blocks()) {
    if (block.size()) scale = std::max(scale, block.h.cwiseAbs().maxCoeff());
  }
  for (const ConeBlock& block : problem.cone_blocks()) {
    if (block.size()) {
      scale = std::max(scale, block.b.cwiseAbs().maxCoeff());
      scale = std::max(scale, block.a.cwiseAbs().maxCoeff());
    }
  }
  return 1.0 + scale;
}

}  // namespace

void SolveWithIpopt(const Options& options, const Problem& problem, Solution* solution,
                    Summary* summary) {
  const Clock::time_point start = Clock::now();
  const double prior_setup_s =
      summary->setup_time_s;  // conic::Solve's validation, if it came first
  *summary = Summary();
  *solution = Solution();
  summary->backend = Backend::kIpopt;
  summary->num_variables = problem.num_variables();
  summary->num_linear = problem.num_linear();
  summary->num_cones = problem.num_cones();
  const int n = problem.num_variables();

  std::string error;
  if (!options.IsValid(&error)) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "options." + error;
    return;
  }
  if (n < 1) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "num_variables: 0; the Ipopt backend needs at least one variable";
    return;
  }
  if (std::string e = CheckFinite(problem); !e.empty()) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = e;
    return;
  }
  // A cone with g_j = 0 and b_j < 0 can hold for no x.
  for (const ConeBlock& block : problem.cone_blocks()) {
    for (int j = 0; j < block.size(); ++j) {
      if (block.b[j] < 0 && block.g.row(j).isZero(0.0)) {
        summary->termination = Termination::kInfeasible;
        summary->message = Format("cone block '%s' cone %d: |a + A x| <= b = %g < 0 for every x",
                                  block.name.c_str(), j, block.b[j]);
        solution->x = Eigen::VectorXd::Zero(n);
        return;
      }
    }
  }

  nlp::Options nlp_options;
  nlp_options.max_iterations = options.max_iterations;
  nlp_options.tolerance =
      std::max(1e-14, 0.1 * std::min(options.feasibility_tolerance, options.gap_tolerance));
  nlp_options.constraint_tolerance = options.feasibility_tolerance;
  nlp_options.acceptable_tolerance = std::max(nlp_options.tolerance, 1e-7);
  nlp_options.adaptive_barrier = true;
  // No bound relaxation: the smoothing already uses the feasibility budget.
  nlp_options.relax_bounds = false;
  nlp_options.hessian = nlp::HessianMode::kExact;
  nlp_options.log_iterations = options.log_iterations;

  // Continuation on delta: the curvature of phi_j is 1/rho_j <= 1/delta, so a tiny delta from the
  // start (x = 0 may sit on an apex) stalls Ipopt; solve with delta = 1e-2, 1e-6, ... of the data
  // scale first, each stage starting from the previous answer. A stage that finds the (larger)
  // smoothed set infeasible or the objective unbounded decides the problem.
  const double scale = DataScale(problem);
  const double final_delta = 0.1 * options.feasibility_tolerance * scale;
  std::vector<double> deltas;
  for (double d = 1e-2 * scale; d > 1e3 * final_delta; d *= 1e-4) deltas.push_back(d);
  deltas.push_back(final_delta);
  std::unique_ptr<SmoothReformulation> reformulation;
  nlp::Solution nlp_solution;
  nlp::Summary nlp_summary;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(n);
  summary->setup_time_s = prior_setup_s + Seconds(start);
  for (size_t stage = 0; stage < deltas.size(); ++stage) {
    const Clock::time_point stage_start = Clock::now();
    reformulation = std::make_unique<SmoothReformulation>(problem, deltas[stage]);
    const nlp::Problem nlp_problem = reformulation->ToNlp();
    if (options.time_limit_s > 0) {
      nlp_options.time_limit_s = std::max(1e-6, options.time_limit_s - Seconds(start));
    }
    summary->setup_time_s += Seconds(stage_start);
    nlp::Solve(nlp_options, nlp_problem, x0, &nlp_solution, &nlp_summary);
    summary->setup_time_s += nlp_summary.setup_time_s;
    summary->solve_time_s += nlp_summary.solve_time_s;
    summary->iterations += nlp_summary.iterations;
    if (!nlp_summary.full_log.empty()) {
      summary->full_log += Format("smoothing delta = %.3e\n", deltas[stage]) + nlp_summary.full_log;
    }
    if (!nlp_summary.IsSolutionUsable() || nlp_solution.x.size() != n) break;
    x0 = nlp_solution.x;
  }

  switch (nlp_summary.termination) {
    case nlp::Termination::kConverged:
      summary->termination = Termination::kConverged;
      break;
    case nlp::Termination::kAcceptable:
      summary->termination = Termination::kConverged;
      summary->message = "Ipopt converged only to its acceptable tolerance";
      break;
    case nlp::Termination::kInfeasible:
      summary->termination = Termination::kInfeasible;
      summary->message = "Ipopt converged to a point of minimal infeasibility (no certificate)";
      break;
    case nlp::Termination::kDiverging:
      summary->termination = Termination::kUnbounded;
      summary->message = "Ipopt's iterates diverged (no certificate)";
      break;
    case nlp::Termination::kIterationLimit:
      summary->termination = Termination::kIterationLimit;
      summary->message =
          nlp_summary.message.empty() ? "Ipopt reached the iteration limit" : nlp_summary.message;
      break;
    case nlp::Termination::kTimeLimit:
      summary->termination = Termination::kTimeLimit;
      summary->message =
          nlp_summary.message.empty() ? "Ipopt reached the time limit" : nlp_summary.message;
      break;
    case nlp::Termination::kInvalidProblem:
      summary->termination = Termination::kInvalidProblem;
      summary->message = nlp_summary.message;
      break;
    case nlp::Termination::kEvaluationError:
    case nlp::Termination::kNumericalFailure:
      summary->termination = Termination::kNumericalFailure;
      summary->message = nlp_summary.message;
      break;
  }

  solution->x = nlp_solution.x.size() == n ? nlp_solution.x : Eigen::VectorXd::Zero(n);
  solution->objective = problem.objective().dot(solution->x);
  summary->objective = solution->objective;
  if (nlp_solution.lambda.size() != reformulation->num_rows()) return;

  // Conic multipliers from Ipopt's (see the top of this file).
  const Eigen::VectorXd& lambda = nlp_solution.lambda;
  solution->z_linear = lambda.head(problem.num_linear());
  solution->z_cones.resize(problem.num_cones(), 3);
  reformulation->Evaluate(solution->x);
  Eigen::VectorXd residual = problem.objective();  // c + G'z - sum_j D_j' z_j
  double dual_objective = 0.0;                     // -h'z - sum_j <s0_j, z_j>
  int row = 0;
  for (const LinearBlock& block : problem.linear_blocks()) {
    const auto z = solution->z_linear.segment(row, block.size());
    residual.noalias() += block.G.transpose() * z;
    dual_objective -= block.h.dot(z);
    row += block.size();
  }
  int cone = 0;
  for (const SmoothConeBlock& s : reformulation->cones()) {
    const int m = s.block->size();
    const auto mu = lambda.segment(s.row_offset, m);
    auto z = solution->z_cones.middleRows(cone, m);
    z.col(0) = mu;
    z.col(1) = -mu.cwiseProduct(s.u_re).cwiseQuotient(s.rho);
    z.col(2) = -mu.cwiseProduct(s.u_im).cwiseQuotient(s.rho);
    residual.noalias() -= s.block->g.transpose() * z.col(0);
    residual.noalias() -= s.A_re.transpose() * z.col(1);
    residual.noalias() -= s.A_im.transpose() * z.col(2);
    dual_objective -= s.block->b.dot(z.col(0)) + s.a_re.dot(z.col(1)) + s.a_im.dot(z.col(2));
    cone += m;
  }
  summary->primal_residual = std::max(0.0, problem.MaxViolation(solution->x)) / DataScale(problem);
  summary->dual_residual =
      residual.lpNorm<Eigen::Infinity>() / (1.0 + problem.objective().lpNorm<Eigen::Infinity>());
  summary->gap =
      std::abs(solution->objective - dual_objective) / (1.0 + std::abs(solution->objective));
}

}  // namespace servotune::conic::internal
