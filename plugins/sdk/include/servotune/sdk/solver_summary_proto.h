// The solvers in the shared messages (common.proto): their Summary structs as SolverSummary, one
// ToProto per kind, so that a result says how each solve ended in the words the sdk's
// TerminationName gives and no plugin writes termination strings of its own (DesignOutcome.solver
// and the per-axis / per-mode summaries of the results); and the requests' ConicBackend.
#pragma once

#include <string_view>

#include "servotune/sdk/ccp/bisection.h"
#include "servotune/sdk/ccp/ccp.h"
#include "servotune/sdk/conic/solver.h"
#include "servotune/sdk/ga/ga.h"
#include "servotune/sdk/ga/nelder_mead.h"
#include "servotune/sdk/nlp/solver.h"
#include "servotune/sdk/riccati/care.h"
#include "servotune/sdk/status.h"
#include "servotune/v1/common.pb.h"

namespace servotune {

namespace conic {
// One conic solve: backend, termination, residuals, gap, times, FullReport.
void ToProto(const Summary& summary, v1::SolverSummary* proto);

// A request's backend, its DEFAULT already replaced by the plugin's (request_defaults.h); DEFAULT
// or an unknown value is an error naming `field`.
StatusOr<Backend> BackendFromProto(v1::ConicBackend backend, std::string_view field);
}  // namespace conic

namespace ccp {
// A sequential convexification whose convex steps ran on `backend`: solver = the backend's name,
// termination = the CCP's, objective and primal_residual = the final objective and violation,
// iterations and solve_time_s = the totals over every conic solve, full_report = its FullReport.
void ToProto(const Summary& summary, conic::Backend backend, v1::SolverSummary* proto);

// A bisection on alpha whose trials are CCPs on `backend` (ccp/bisection.h): termination
// "converged" (bracket within tolerance, or alpha_max feasible), "iteration_limit" (a feasible
// alpha but the bracket not closed in max_steps) or "infeasible" (alpha_min infeasible); objective
// = alpha_ok; message and full_report = its BriefReport and FullReport; iterations and
// solve_time_s = conic_iterations and conic_time_s, the totals over every conic solve of every
// trial (the bisection itself does not see them).
void ToProto(const BisectionSummary& summary, conic::Backend backend, int conic_iterations,
             double conic_time_s, v1::SolverSummary* proto);
}  // namespace ccp

namespace ga {
// solver "ga": iterations = generations, objective = the best cost.
void ToProto(const Summary& summary, v1::SolverSummary* proto);
// solver "nelder_mead".
void ToProto(const NelderMeadSummary& summary, v1::SolverSummary* proto);
}  // namespace ga

namespace nlp {
// solver "ipopt": primal_residual = the constraint violation, dual_residual = the dual
// infeasibility (both unscaled).
void ToProto(const Summary& summary, v1::SolverSummary* proto);
}  // namespace nlp

namespace riccati {
// solver "riccati_schur (LAPACK dgees)": iterations = the Newton refinement steps, primal_residual
// = the relative residual.
void ToProto(const CareSummary& summary, v1::SolverSummary* proto);
}  // namespace riccati

// A solve the request turned off: `solver` with termination "skipped".
void SkippedToProto(std::string_view solver, v1::SolverSummary* proto);

// Adds one part's solves to a total over several (e.g. every axis of a design): iterations and
// times summed, residuals and gap the largest, messages and reports one line / block per part, and
// the termination the first part's that did not converge (else "converged").
void AddSolves(const v1::SolverSummary& part, v1::SolverSummary* total);

}  // namespace servotune
