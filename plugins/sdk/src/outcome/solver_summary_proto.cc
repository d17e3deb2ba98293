#include "servotune/sdk/solver_summary_proto.h"

#include <algorithm>
#include <string>

namespace servotune {

namespace conic {
void ToProto(const Summary& s, v1::SolverSummary* proto) {
  proto->set_solver(BackendName(s.backend));
  proto->set_termination(TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.iterations);
  proto->set_objective(s.objective);
  proto->set_primal_residual(s.primal_residual);
  proto->set_dual_residual(s.dual_residual);
  proto->set_gap(s.gap);
  proto->set_setup_time_s(s.setup_time_s);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}

StatusOr<Backend> BackendFromProto(v1::ConicBackend backend, std::string_view field) {
  switch (backend) {
    case v1::CONIC_BACKEND_NATIVE:
      return Backend::kNative;
    case v1::CONIC_BACKEND_IPOPT:
      return Backend::kIpopt;
    default:
      return InvalidArgument(std::string(field), std::to_string(static_cast<int>(backend)) +
                                                     " is not CONIC_BACKEND_NATIVE or "
                                                     "CONIC_BACKEND_IPOPT");
  }
}
}  // namespace conic

namespace ccp {
void ToProto(const Summary& s, conic::Backend backend, v1::SolverSummary* proto) {
  proto->set_solver(conic::BackendName(backend));
  proto->set_termination(TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.solver_iterations);
  proto->set_objective(s.final_objective);
  proto->set_primal_residual(s.final_violation);
  proto->set_solve_time_s(s.solver_time_s);
  proto->set_full_report(s.FullReport());
}

void ToProto(const BisectionSummary& s, conic::Backend backend, int conic_iterations,
             double conic_time_s, v1::SolverSummary* proto) {
  proto->set_solver(conic::BackendName(backend));
  proto->set_termination(!s.feasible   ? "infeasible"
                         : s.converged ? "converged"
                                       : "iteration_limit");
  proto->set_message(s.BriefReport());
  proto->set_iterations(conic_iterations);
  proto->set_objective(s.alpha);
  proto->set_solve_time_s(conic_time_s);
  proto->set_full_report(s.FullReport());
}
}  // namespace ccp

namespace ga {
void ToProto(const Summary& s, v1::SolverSummary* proto) {
  proto->set_solver("ga");
  proto->set_termination(TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.generations);
  proto->set_objective(s.cost);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}

void ToProto(const NelderMeadSummary& s, v1::SolverSummary* proto) {
  proto->set_solver("nelder_mead");
  proto->set_termination(TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.iterations);
  proto->set_objective(s.cost);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}
}  // namespace ga

namespace nlp {
void ToProto(const Summary& s, v1::SolverSummary* proto) {
  proto->set_solver("ipopt");
  proto->set_termination(TerminationName(s.termination));
  proto->set_message(s.message);
  proto->set_iterations(s.iterations);
  proto->set_objective(s.objective);
  proto->set_primal_residual(s.constraint_violation);
  proto->set_dual_residual(s.dual_infeasibility);
  proto->set_setup_time_s(s.setup_time_s);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}
}  // namespace nlp

namespace riccati {
void ToProto(const CareSummary& s, v1::SolverSummary* proto) {
  proto->set_solver("riccati_schur (LAPACK dgees)");
  proto->set_termination(s.termination);
  proto->set_message(s.message);
  proto->set_iterations(s.refinement_steps);
  proto->set_primal_residual(s.relative_residual);
  proto->set_solve_time_s(s.solve_time_s);
  proto->set_full_report(s.FullReport());
}
}  // namespace riccati

void SkippedToProto(std::string_view solver, v1::SolverSummary* proto) {
  proto->set_solver(std::string(solver));
  proto->set_termination("skipped");
}

void AddSolves(const v1::SolverSummary& part, v1::SolverSummary* total) {
  const bool first = total->solver().empty() && total->termination().empty();
  if (first) total->set_solver(part.solver());
  if (first || total->termination() == "converged") total->set_termination(part.termination());
  auto append = [](const std::string& text, const char* separator, std::string* to) {
    if (text.empty()) return;
    if (!to->empty()) *to += separator;
    *to += text;
  };
  append(part.message(), "\n", total->mutable_message());
  append(part.full_report(), "", total->mutable_full_report());
  total->set_iterations(total->iterations() + part.iterations());
  total->set_primal_residual(std::max(total->primal_residual(), part.primal_residual()));
  total->set_dual_residual(std::max(total->dual_residual(), part.dual_residual()));
  total->set_gap(std::max(total->gap(), part.gap()));
  total->set_setup_time_s(total->setup_time_s() + part.setup_time_s());
  total->set_solve_time_s(total->solve_time_s() + part.solve_time_s());
}

}  // namespace servotune
