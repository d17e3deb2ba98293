// nlp::Solve: an Ipopt::TNLP over the callbacks of an nlp::Problem.
#include "servotune/sdk/nlp/solver.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>

#include "core/report_text.h"

namespace servotune::nlp {
namespace {

using Ipopt::Index;
using Ipopt::Number;
using ::servotune::internal::Clock;
using ::servotune::internal::Format;
using ::servotune::internal::Seconds;

// Ipopt reads bounds beyond +-1e19 (its nlp_{lower,upper}_bound_inf) as absent.
constexpr double kIpoptInfinity = 1e19;

double IpoptBound(double v) { return std::clamp(v, -kIpoptInfinity, kIpoptInfinity); }

class IpoptAdapter : public Ipopt::TNLP {
 public:
  IpoptAdapter(const Problem& problem, const Options& options, const Eigen::VectorXd& x0,
               bool exact_hessian, Clock::time_point start, Solution* solution)
      : problem_(problem),
        options_(options),
        x0_(x0),
        exact_hessian_(exact_hessian),
        start_(start),
        solution_(solution),
        n_(problem.num_variables),
        m_(problem.num_constraints),
        x_(n_),
        lambda_(m_) {
    if (m_ > 0 && problem_.dense_jacobian) jacobian_.resize(m_, n_);
    if (problem_.dense_hessian) hessian_.resize(n_, n_);
  }

  int jacobian_nonzeros() const {
    if (m_ == 0) return 0;
    return problem_.sparse_jacobian ? problem_.jacobian_pattern.size() : m_ * n_;
  }
  int hessian_nonzeros() const {
    if (!exact_hessian_) return 0;
    return problem_.sparse_hessian ? problem_.hessian_pattern.size() : n_ * (n_ + 1) / 2;
  }
  bool evaluation_failed() const { return evaluation_failures_ > 0; }
  const std::string& evaluation_error() const { return evaluation_error_; }
  bool time_limit_reached() const { return time_limit_reached_; }
  int objective_evaluations() const { return objective_evaluations_; }
  int constraint_evaluations() const { return constraint_evaluations_; }
  const std::string& log() const { return log_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = m_;
    nnz_jac_g = jacobian_nonzeros();
    nnz_h_lag = hessian_nonzeros();
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (int i = 0; i < n_; ++i) {
      x_l[i] =
          problem_.variable_lower.size() ? IpoptBound(problem_.variable_lower[i]) : -kIpoptInfinity;
      x_u[i] =
          problem_.variable_upper.size() ? IpoptBound(problem_.variable_upper[i]) : kIpoptInfinity;
    }
    for (int i = 0; i < m_; ++i) {
      g_l[i] = IpoptBound(problem_.constraint_lower[i]);
      g_u[i] = IpoptBound(problem_.constraint_upper[i]);
    }
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (init_z || init_lambda) return false;  // no multiplier warm start offered
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n_) = x0_;
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    ++objective_evaluations_;
    return Guard("objective", [&] { return problem_.objective(X(x), &obj_value); });
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* grad_f) override {
    return Guard("gradient",
                 [&] { return problem_.gradient(X(x), Eigen::Map<Eigen::VectorXd>(grad_f, n_)); });
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    if (m_ == 0) return true;
    ++constraint_evaluations_;
    return Guard("constraints",
                 [&] { return problem_.constraints(X(x), Eigen::Map<Eigen::VectorXd>(g, m_)); });
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* i_row, Index* j_col,
                  Number* values) override {
    if (m_ == 0) return true;
    if (values == nullptr) {  // structure
      if (problem_.sparse_jacobian) {
        std::copy(problem_.jacobian_pattern.rows.begin(), problem_.jacobian_pattern.rows.end(),
                  i_row);
        std::copy(problem_.jacobian_pattern.cols.begin(), problem_.jacobian_pattern.cols.end(),
                  j_col);
      } else {
        for (int i = 0, e = 0; i < m_; ++i) {
          for (int j = 0; j < n_; ++j, ++e) {
            i_row[e] = i;
            j_col[e] = j;
          }
        }
      }
      return true;
    }
    if (problem_.sparse_jacobian) {
      return Guard("sparse_jacobian", [&] {
        return problem_.sparse_jacobian(X(x), Eigen::Map<Eigen::VectorXd>(values, nele_jac));
      });
    }
    return Guard("dense_jacobian", [&] {
      if (!problem_.dense_jacobian(X(x), &jacobian_)) return false;
      // Row-major, matching the structure above.
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          values, m_, n_) = jacobian_;
      return true;
    });
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index nele_hess, Index* i_row, Index* j_col, Number* values) override {
    if (values == nullptr) {  // structure: lower triangle
      if (problem_.sparse_hessian) {
        std::copy(problem_.hessian_pattern.rows.begin(), problem_.hessian_pattern.rows.end(),
                  i_row);
        std::copy(problem_.hessian_pattern.cols.begin(), problem_.hessian_pattern.cols.end(),
                  j_col);
      } else {
        for (int i = 0, e = 0; i < n_; ++i) {
          for (int j = 0; j <= i; ++j, ++e) {
            i_row[e] = i;
            j_col[e] = j;
          }
        }
      }
      return true;
    }
    if (m_ > 0) lambda_ = Eigen::Map<const Eigen::VectorXd>(lambda, m_);
    if (problem_.sparse_hessian) {
      return Guard("sparse_hessian", [&] {
        return problem_.sparse_hessian(X(x), obj_factor, lambda_,
                                       Eigen::Map<Eigen::VectorXd>(values, nele_hess));
      });
    }
    return Guard("dense_hessian", [&] {
      if (!problem_.dense_hessian(X(x), obj_factor, lambda_, &hessian_)) return false;
      for (int i = 0, e = 0; i < n_; ++i) {
        for (int j = 0; j <= i; ++j, ++e) values[e] = hessian_(i, j);
      }
      return true;
    });
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number* z_l,
                         const Number* z_u, Index, const Number* g, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_->x = Eigen::Map<const Eigen::VectorXd>(x, n_);
    solution_->z_lower = Eigen::Map<const Eigen::VectorXd>(z_l, n_);
    solution_->z_upper = Eigen::Map<const Eigen::VectorXd>(z_u, n_);
    solution_->constraints = Eigen::Map<const Eigen::VectorXd>(g, m_);
    solution_->lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m_);
    solution_->objective = obj_value;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number d_norm, Number regularization_size,
                             Number alpha_du, Number alpha_pr, Index ls_trials,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (options_.log_iterations) {
      if (log_.empty()) {
        log_ =
            " iter     objective       inf_pr    inf_du  lg(mu)   ||d||     lg(rg) alpha_du "
            "alpha_pr ls\n";
      }
      log_ += Format(
          "%4d%c %+.8e %9.2e %9.2e %6.1f %9.2e %6s %8.2e %8.2e %2d\n", iter,
          mode == Ipopt::RestorationPhaseMode ? 'r' : ' ', obj_value, inf_pr, inf_du,
          mu > 0 ? std::log10(mu) : -99.0, d_norm,
          regularization_size > 0 ? Format("%6.1f", std::log10(regularization_size)).c_str() : "-",
          alpha_du, alpha_pr, ls_trials);
    }
    if (options_.time_limit_s > 0 && Seconds(start_) > options_.time_limit_s) {
      time_limit_reached_ = true;
      return false;  // Ipopt stops with User_Requested_Stop
    }
    return true;
  }

 private:
  const Eigen::VectorXd& X(const Number* x) {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n_);
    return x_;
  }

  // Runs a user callback; a false return or an exception is an evaluation failure, which Ipopt
  // answers by shortening its step.
  template <typename F>
  bool Guard(const char* what, F&& f) {
    try {
      if (f()) return true;
      evaluation_error_ = std::string(what) + " could not be evaluated";
    } catch (const std::exception& e) {
      evaluation_error_ = std::string(what) + " threw: " + e.what();
    }
    ++evaluation_failures_;
    return false;
  }

  const Problem& problem_;
  const Options& options_;
  const Eigen::VectorXd& x0_;
  const bool exact_hessian_;
  const Clock::time_point start_;
  Solution* solution_;
  const int n_, m_;
  Eigen::VectorXd x_;
  Eigen::VectorXd lambda_;
  Eigen::MatrixXd jacobian_;
  Eigen::MatrixXd hessian_;
  int evaluation_failures_ = 0;
  std::string evaluation_error_;
  bool time_limit_reached_ = false;
  int objective_evaluations_ = 0;
  int constraint_evaluations_ = 0;
  std::string log_;
};

const char* IpoptStatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown";
}

Termination ToTermination(Ipopt::ApplicationReturnStatus status, const IpoptAdapter& adapter) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Feasible_Point_Found:
      return Termination::kConverged;
    case Ipopt::Solved_To_Acceptable_Level:
      return Termination::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return Termination::kInfeasible;
    case Ipopt::Diverging_Iterates:
      return Termination::kDiverging;
    case Ipopt::Maximum_Iterations_Exceeded:
      return Termination::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return Termination::kTimeLimit;
    case Ipopt::User_Requested_Stop:
      return adapter.time_limit_reached() ? Termination::kTimeLimit
                                          : Termination::kNumericalFailure;
    case Ipopt::Invalid_Number_Detected:
      return Termination::kEvaluationError;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Invalid_Option:
      return Termination::kInvalidProblem;
    default:
      return adapter.evaluation_failed() ? Termination::kEvaluationError
                                         : Termination::kNumericalFailure;
  }
}

}  // namespace

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kConverged:
      return "converged";
    case Termination::kAcceptable:
      return "acceptable";
    case Termination::kInfeasible:
      return "infeasible";
    case Termination::kDiverging:
      return "diverging";
    case Termination::kIterationLimit:
      return "iteration_limit";
    case Termination::kTimeLimit:
      return "time_limit";
    case Termination::kEvaluationError:
      return "evaluation_error";
    case Termination::kNumericalFailure:
      return "numerical_failure";
    case Termination::kInvalidProblem:
      return "invalid_problem";
  }
  return "unknown";
}

bool Options::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (max_iterations < 0)
    return fail("max_iterations: " + std::to_string(max_iterations) + " is negative");
  if (!(tolerance > 0)) return fail(Format("tolerance: %g is not positive", tolerance));
  if (!(constraint_tolerance > 0)) {
    return fail(Format("constraint_tolerance: %g is not positive", constraint_tolerance));
  }
  if (!(acceptable_tolerance >= tolerance)) {
    return fail(Format("acceptable_tolerance: %g is smaller than tolerance %g",
                       acceptable_tolerance, tolerance));
  }
  if (!(time_limit_s >= 0)) return fail(Format("time_limit_s: %g is negative", time_limit_s));
  if (limited_memory_history < 1) {
    return fail("limited_memory_history: " + std::to_string(limited_memory_history) +
                " is not positive");
  }
  if (print_level < 0 || print_level > 12) {
    return fail("print_level: " + std::to_string(print_level) + " is not in 0..12");
  }
  return true;
}

std::string Summary::BriefReport() const {
  return Format("nlp/ipopt: %s (%s), %d iterations, f = %.10g, |c viol| = %.2e, %.3f s",
                TerminationName(termination), ipopt_status.c_str(), iterations, objective,
                constraint_violation, setup_time_s + solve_time_s);
}

std::string Summary::FullReport() const {
  std::string r = "Ipopt NLP solver summary\n";
  r += Format("  %-24s %d\n", "variables", num_variables);
  r += Format("  %-24s %d\n", "constraints", num_constraints);
  r += Format("  %-24s %d\n", "Jacobian non-zeros", jacobian_nonzeros);
  r += Format("  %-24s %s\n", "Hessian",
              exact_hessian ? Format("exact, %d non-zeros", hessian_nonzeros).c_str()
                            : "limited-memory BFGS");
  r += Format("  %-24s %d\n", "iterations", iterations);
  r += Format("  %-24s %d / %d\n", "f / c evaluations", objective_evaluations,
              constraint_evaluations);
  r += Format("  %-24s %.12g\n", "objective", objective);
  r += Format("  %-24s %.3e\n", "constraint violation", constraint_violation);
  r += Format("  %-24s %.3e\n", "dual infeasibility", dual_infeasibility);
  r += Format("  %-24s %.3e\n", "complementarity", complementarity);
  r += Format("  %-24s %.6f s\n", "setup time", setup_time_s);
  r += Format("  %-24s %.6f s\n", "solve time", solve_time_s);
  r += Format("  %-24s %s (Ipopt: %s)\n", "termination", TerminationName(termination),
              ipopt_status.c_str());
  if (!message.empty()) r += "  " + message + "\n";
  if (!full_log.empty()) r += full_log;
  return r;
}

void Solve(const Options& options, const Problem& problem, const Eigen::VectorXd& x0,
           Solution* solution, Summary* summary) {
  const Clock::time_point start = Clock::now();
  *summary = Summary();
  *solution = Solution();
  summary->num_variables = problem.num_variables;
  summary->num_constraints = problem.num_constraints;

  std::string error;
  if (!options.IsValid(&error)) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "options." + error;
    return;
  }
  if (Status s = problem.Validate(); !s.ok()) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "problem." + s.field() + ": " + s.message();
    return;
  }
  if (x0.size() != problem.num_variables || !x0.allFinite()) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = x0.size() != problem.num_variables
                           ? Format("x0: has %d entries, expected %d", static_cast<int>(x0.size()),
                                    problem.num_variables)
                           : std::string("x0: is not finite");
    return;
  }
  if (options.hessian == HessianMode::kExact && !problem.has_hessian()) {
    summary->termination = Termination::kInvalidProblem;
    summary->message = "options.hessian: exact, but the problem gives no Hessian";
    return;
  }
  const bool exact_hessian =
      problem.has_hessian() && options.hessian != HessianMode::kLimitedMemory;

  Ipopt::SmartPtr<IpoptAdapter> adapter =
      new IpoptAdapter(problem, options, x0, exact_hessian, start, solution);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
      new Ipopt::IpoptApplication(/*create_console_out=*/options.print_level > 0);
  Ipopt::OptionsList& ipopt = *app->Options();
  ipopt.SetStringValue("sb", "yes");  // no banner
  ipopt.SetIntegerValue("print_level", options.print_level);
  ipopt.SetIntegerValue("max_iter", options.max_iterations);
  ipopt.SetNumericValue("tol", options.tolerance);
  ipopt.SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  ipopt.SetNumericValue("acceptable_tol", options.acceptable_tolerance);
  ipopt.SetNumericValue("acceptable_constr_viol_tol",
                        std::max(100 * options.constraint_tolerance, 1e-8));
  // Ipopt relaxes every bound by bound_relax_factor * max(1, |bound|) for robustness; keep that
  // well inside the constraint tolerance.
  ipopt.SetNumericValue(
      "bound_relax_factor",
      options.relax_bounds ? std::min(1e-8, 0.1 * options.constraint_tolerance) : 0.0);
  ipopt.SetStringValue("mu_strategy", options.adaptive_barrier ? "adaptive" : "monotone");
  ipopt.SetStringValue("hessian_approximation", exact_hessian ? "exact" : "limited-memory");
  ipopt.SetIntegerValue("limited_memory_max_history", options.limited_memory_history);
  if (options.minimum_fill_ordering) ipopt.SetIntegerValue("mumps_pivot_order", 2);  // AMF
  if (options.check_derivatives) {
    ipopt.SetStringValue("derivative_test", exact_hessian ? "second-order" : "first-order");
  }
  Ipopt::ApplicationReturnStatus status = app->Initialize();
  summary->jacobian_nonzeros = adapter->jacobian_nonzeros();
  summary->hessian_nonzeros = adapter->hessian_nonzeros();
  summary->exact_hessian = exact_hessian;
  summary->setup_time_s = Seconds(start);
  if (status == Ipopt::Solve_Succeeded) {
    const Clock::time_point solve_start = Clock::now();
    status = app->OptimizeTNLP(Ipopt::GetRawPtr(adapter));
    summary->solve_time_s = Seconds(solve_start);
  }

  summary->ipopt_status = IpoptStatusName(status);
  summary->termination = ToTermination(status, *adapter);
  summary->objective_evaluations = adapter->objective_evaluations();
  summary->constraint_evaluations = adapter->constraint_evaluations();
  summary->full_log = adapter->log();
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats)) {
    summary->iterations = stats->IterationCount();
    double kkt_error = 0.0;
    stats->Infeasibilities(summary->dual_infeasibility, summary->constraint_violation,
                           summary->complementarity, kkt_error);
  }
  if (solution->x.size() == 0) solution->x = x0;  // Ipopt stopped before its first iterate
  summary->objective = solution->objective;
  switch (summary->termination) {
    case Termination::kConverged:
      break;
    case Termination::kAcceptable:
      summary->message = "converged only to the acceptable tolerance";
      break;
    case Termination::kTimeLimit:
      summary->message = Format("stopped at the time limit of %g s", options.time_limit_s);
      break;
    case Termination::kEvaluationError:
      summary->message = adapter->evaluation_error().empty() ? "a callback returned NaN or Inf"
                                                             : adapter->evaluation_error();
      break;
    default:
      summary->message = std::string("Ipopt returned ") + summary->ipopt_status;
      if (adapter->evaluation_failed())
        summary->message += "; last: " + adapter->evaluation_error();
  }
}

}  // namespace servotune::nlp
