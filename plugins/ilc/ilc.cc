// The ilc plugin's method (ilc.h): the request read (request.h), then one update in lifted or
// basis mode, and the result with its report and DesignOutcome.
#include "ilc.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "basis_update.h"
#include "lifted_update.h"
#include "request.h"
#include "servotune/sdk/design_outcome.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/solver_summary_proto.h"
#include "servotune/sdk/text.h"

namespace servotune::ilc {
namespace {

// names[i], or "<fallback><i>" (built by appending: GCC 12 warns falsely, -Wrestrict, on
// fallback + std::to_string(i)).
std::string ChannelName(const google::protobuf::RepeatedPtrField<std::string>& names, int i,
                        const char* fallback) {
  if (i < names.size()) return names[i];
  std::string name(fallback);
  name += std::to_string(i);
  return name;
}

double Rms(const Eigen::VectorXd& v) {
  return v.size() ? std::sqrt(v.squaredNorm() / v.size()) : 0.0;
}

std::string ParameterUnit(const std::string& input_unit, const std::string& output_unit,
                          int order) {
  std::string unit = input_unit;
  if (order == 1) unit += " s";
  if (order > 1) unit += " s^" + std::to_string(order);
  return unit + "/" + output_unit;
}

// The constrained update's solver facts; an unusable solution makes the result infeasible.
void ConstrainedOutcome(const nlp::Summary& summary, v1::DesignOutcome* outcome) {
  nlp::ToProto(summary, outcome->mutable_solver());
  if (!summary.IsSolutionUsable()) {
    outcome->set_feasible(false);
    outcome->set_explanation("the constrained update (Ipopt) ended " +
                             std::string(nlp::TerminationName(summary.termination)) + ": " +
                             summary.message);
  }
}

// f_{j+1} = Q (f_j + L e_j) (M 1.12) with the banded lifted matrices.
Status UpdateLiftedMode(const v1::IlcRequest& request, const IlcInput& in, std::ostream& report,
                        v1::IlcResult* result) {
  if (in.evaluate_only)
    return InvalidArgument("error", "absent: lifted mode needs the error of trial j");
  StatusOr<Eigen::MatrixXd> f_j = ReadLiftedFeedforward(request, in);
  if (!f_j.ok()) return f_j.status();
  StatusOr<double> tol = ReadBandTolerance(request);
  if (!tol.ok()) return tol.status();
  LiftedOptions lifted_options;
  lifted_options.max_abs_input = in.options.max_abs_input;
  auto lifted = UpdateLifted(in.model, in.weights, *f_j, in.error, *tol, lifted_options);
  if (!lifted.ok()) return lifted.status();
  WriteRealMatrix(lifted->feedforward, result->mutable_feedforward());
  WriteRealMatrix(lifted->predicted_error, result->mutable_predicted_error());
  result->set_convergence_value(lifted->convergence_value);
  result->set_monotonic(lifted->convergence_value < 1.0);
  result->mutable_outcome()->set_feasible(true);
  if (lifted->constrained) {
    ConstrainedOutcome(lifted->summary, result->mutable_outcome());
    report << "actuator limits: box-constrained QP by Ipopt: " << lifted->summary.BriefReport()
           << "\n";
  }
  result->set_rank(static_cast<uint32_t>(in.n * in.samples));
  for (int o = 0; o < in.n; ++o) {
    result->add_predicted_error_rms(Rms(lifted->predicted_error.row(o).transpose()));
  }
  report << "lifted norm-optimal ILC (M 1.12), CHOLMOD on banded M, bandwidth";
  for (int b : lifted->bandwidth) report << " " << b;
  report << " samples\n";
  return Status::Ok();
}

// The warnings of a basis update: (5.38) >= 1, and the parameters the normal matrix leaves
// unexcited.
void AddUpdateWarnings(const v1::IlcRequest& request, const IlcInput& in,
                       const std::vector<ParameterIndex>& parameters, const BasisFunctions& basis,
                       const BasisUpdate& update, v1::IlcResult* result) {
  const int count = static_cast<int>(parameters.size());
  if (update.convergence_value >= 1.0) {
    result->add_warnings("(5.38) = " + Number(update.convergence_value) +
                         " >= 1: monotonic convergence is not guaranteed for these weights");
  }
  if (update.rank < count) {
    std::string idle;
    for (int p = 0; p < count; ++p) {
      const ParameterIndex& at = parameters[p];
      if (basis.psi[at.output].col(at.basis).isZero(0.0)) {
        idle += (idle.empty() ? "" : ", ") + in.basis_names[at.basis] + "[" +
                ChannelName(request.input_names(), at.input, "u") + "<-" +
                ChannelName(request.output_names(), at.output, "y") + "]";
      }
    }
    result->add_warnings("rank " + std::to_string(update.rank) + " < " + std::to_string(count) +
                         " parameters: the unexcited ones keep their value" +
                         (idle.empty() ? std::string() : " (zero basis functions: " + idle + ")"));
  }
}

// theta_{j+1} with names and physical units, and Psi (row o * n_basis + b).
void ParametersToProto(const v1::IlcRequest& request, const IlcInput& in,
                       const std::vector<ParameterIndex>& parameters, const BasisFunctions& basis,
                       const Eigen::VectorXd& theta, std::ostream& report, v1::IlcResult* result) {
  for (size_t p = 0; p < parameters.size(); ++p) {
    const ParameterIndex& at = parameters[p];
    const std::string input = ChannelName(request.input_names(), at.input, "u");
    const std::string output = ChannelName(request.output_names(), at.output, "y");
    const std::string in_unit =
        at.input < request.input_units_size() ? request.input_units(at.input) : "[" + input + "]";
    const std::string out_unit = at.output < request.output_units_size()
                                     ? request.output_units(at.output)
                                     : "[" + output + "]";
    v1::IlcParameter* parameter = result->add_parameters();
    parameter->set_basis(in.basis_names[at.basis]);
    parameter->set_input(input);
    parameter->set_output(output);
    parameter->set_name(in.basis_names[at.basis] + "[" + input + "<-" + output + "]");
    parameter->set_value(theta[p]);
    parameter->set_unit(ParameterUnit(in_unit, out_unit, in.orders[at.basis]));
    result->add_theta(theta[p]);
    report << "  " << std::left << std::setw(28) << parameter->name() << std::right << std::setw(16)
           << std::setprecision(8) << theta[p] << "  " << parameter->unit() << "\n";
  }
  const int bases = static_cast<int>(in.orders.size());
  Eigen::MatrixXd psi(in.n * bases, in.samples);
  for (int o = 0; o < in.n; ++o) {
    for (int b = 0; b < bases; ++b) {
      psi.row(o * bases + b) = basis.psi[o].col(b).transpose();
      result->add_basis_function_names(in.basis_names[b] + "(" +
                                       ChannelName(request.output_names(), o, "y") + ")");
    }
  }
  WriteRealMatrix(psi, result->mutable_basis_functions());
}

// theta_{j+1} = Q theta_j + L e_j (5.34-5.36) for u_ff = Psi theta (5.33), or the evaluation of
// theta_j without an error.
Status UpdateBasisMode(const v1::IlcRequest& request, const IlcInput& in, std::ostream& report,
                       v1::IlcResult* result) {
  auto basis = MakeBasisFunctions(in.reference, in.orders, in.differentiator, in.sample_time_s);
  if (!basis.ok()) return basis.status();
  const std::vector<ParameterIndex> parameters =
      Parameterization(in.structure, in.n, static_cast<int>(in.orders.size()));
  const int count = static_cast<int>(parameters.size());
  StatusOr<Eigen::VectorXd> theta_j = ReadTheta(request, in, count);
  if (!theta_j.ok()) return theta_j.status();
  Eigen::VectorXd theta = *theta_j;
  Eigen::MatrixXd feedforward;
  result->mutable_outcome()->set_feasible(true);
  if (in.evaluate_only) {
    feedforward = Feedforward(parameters, *basis, in.n, *theta_j);
    report << "evaluation of theta_j (no error given: no update)\n";
  } else {
    auto update =
        UpdateParameters(parameters, *basis, in.model, in.weights, *theta_j, in.error, in.options);
    if (!update.ok()) return update.status();
    theta = update->theta;
    feedforward = update->feedforward;
    WriteRealMatrix(update->predicted_error, result->mutable_predicted_error());
    for (int o = 0; o < in.n; ++o) {
      result->add_predicted_error_rms(Rms(update->predicted_error.row(o).transpose()));
    }
    result->set_convergence_value(update->convergence_value);
    result->set_monotonic(update->convergence_value < 1.0);
    result->set_rank(static_cast<uint32_t>(update->rank));
    AddUpdateWarnings(request, in, parameters, *basis, *update, result);
    if (update->constrained) {
      ConstrainedOutcome(update->summary, result->mutable_outcome());
      report << "actuator limits: constrained QP by Ipopt: " << update->summary.BriefReport()
             << "\n";
    }
    report << "(5.38) convergence value " << update->convergence_value
           << (update->convergence_value < 1.0 ? " < 1: monotonic" : " >= 1: NOT monotonic")
           << ", normal matrix rank " << update->rank << "/" << count << "\n";
  }
  WriteRealMatrix(feedforward, result->mutable_feedforward());
  ParametersToProto(request, in, parameters, *basis, theta, report, result);
  report << "basis functions by the " << in.differentiator_name << " differentiator ("
         << (in.differentiator == Differentiator::kBackward ? "M 4.12" : "M 4.31") << "), "
         << in.structure_name << " structure ("
         << (in.structure == Structure::kFull ? "M 5.44" : "M 5.43") << ")\n";
  return Status::Ok();
}

}  // namespace

Status Design(const v1::IlcRequest& request, v1::IlcResult* result) {
  result->Clear();
  StatusOr<IlcInput> in = ReadRequest(request);
  if (!in.ok()) return in.status();
  std::ostringstream report;
  report << "ilc update (" << in->mode << " mode), " << in->n << (in->n == 1 ? " axis" : " axes")
         << ", N = " << in->samples << " samples at T_s = " << in->sample_time_s << " s\n";
  for (int o = 0; o < in->n && !in->evaluate_only; ++o)
    result->add_error_rms(Rms(in->error.row(o).transpose()));
  Status updated = in->mode == "lifted" ? UpdateLiftedMode(request, *in, report, result)
                                        : UpdateBasisMode(request, *in, report, result);
  if (!updated.ok()) return updated;

  // The headline figures (ilc.proto): this trial's measured RMS e_j against the RMS the model
  // predicts for e_{j+1}, per output.
  v1::DesignOutcome* outcome = result->mutable_outcome();
  for (int o = 0; o < result->error_rms_size(); ++o) {
    const std::string name = ChannelName(request.output_names(), o, "y");
    report << "  RMS e_j(" << name << ") " << result->error_rms(o) << "  predicted e_j+1 "
           << result->predicted_error_rms(o) << "\n";
    AddMetric(outcome, "error_rms", o < request.output_units_size() ? request.output_units(o) : "",
              result->error_rms(o), result->predicted_error_rms(o), v1::Metric::LOWER, name);
  }
  for (const std::string& w : result->warnings()) report << "warning: " << w << "\n";
  outcome->set_report(report.str());
  return {};
}

}  // namespace servotune::ilc
