#include "ilc.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "basis_update.h"
#include "differentiator.h"
#include "lifted_update.h"
#include "process_sensitivity.h"
#include "servotune/sdk/text.h"

namespace servotune::ilc {
namespace {

// A value in a message, exactly (the round-trip precision).
std::string Num(double v) { return Format("%.17g", v); }

std::string Index(const std::string& field, int i) { return field + "[" + std::to_string(i) + "]"; }

Status CheckFinite(const google::protobuf::RepeatedField<double>& values,
                   const std::string& field) {
  for (int i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return InvalidArgument(Index(field, i), Num(values[i]) + " is not finite");
  }
  return {};
}

// A RealMatrix of the expected size as an Eigen matrix (row-major data).
StatusOr<Eigen::MatrixXd> ReadMatrix(const v1::RealMatrix& m, Eigen::Index rows, Eigen::Index cols,
                                     const std::string& field) {
  if (m.rows() != rows || m.cols() != cols) {
    return InvalidArgument(field, std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                                      " is not " + std::to_string(rows) + " x " +
                                      std::to_string(cols));
  }
  if (m.data_size() != rows * cols) {
    return InvalidArgument(field + ".data", std::to_string(m.data_size()) + " values for " +
                                                std::to_string(rows) + " x " +
                                                std::to_string(cols));
  }
  if (Status s = CheckFinite(m.data(), field + ".data"); !s.ok()) return s;
  return Eigen::MatrixXd(
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          m.data().data(), rows, cols));
}

void WriteMatrix(const Eigen::MatrixXd& m, v1::RealMatrix* out) {
  out->set_rows(static_cast<uint32_t>(m.rows()));
  out->set_cols(static_cast<uint32_t>(m.cols()));
  out->mutable_data()->Resize(static_cast<int>(m.size()), 0.0);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      out->mutable_data()->mutable_data(), m.rows(), m.cols()) = m;
}

// A weight: empty (fallback), one value (times I) or one per channel.
StatusOr<Eigen::VectorXd> ReadWeight(const google::protobuf::RepeatedField<double>& w, int n,
                                     double fallback, bool positive, const std::string& field) {
  if (w.empty()) return Eigen::VectorXd(Eigen::VectorXd::Constant(n, fallback));
  if (w.size() != 1 && w.size() != n) {
    return InvalidArgument(field,
                           std::to_string(w.size()) + " values: give 1 or " + std::to_string(n));
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    const double v = w[w.size() == 1 ? 0 : i];
    if (!std::isfinite(v) || v < 0.0 || (positive && v == 0.0)) {
      return InvalidArgument(
          Index(field, w.size() == 1 ? 0 : i),
          Num(v) + (positive ? " is not positive" : " is negative or not finite"));
    }
    out[i] = v;
  }
  return out;
}

StatusOr<ProcessSensitivity> ReadAxis(const v1::IlcAxisModel& axis, double ts,
                                      const std::string& field) {
  lti::StateSpace plant;
  if (axis.has_discrete()) {
    const v1::IlcStateSpace& d = axis.discrete();
    const Eigen::Index n = d.a().rows();
    auto a = ReadMatrix(d.a(), n, n, field + ".discrete.a");
    if (!a.ok()) return a.status();
    auto b = ReadMatrix(d.b(), n, 1, field + ".discrete.b");
    if (!b.ok()) return b.status();
    auto c = ReadMatrix(d.c(), 1, n, field + ".discrete.c");
    if (!c.ok()) return c.status();
    Eigen::MatrixXd dd = Eigen::MatrixXd::Zero(1, 1);
    if (d.has_d()) {
      auto read = ReadMatrix(d.d(), 1, 1, field + ".discrete.d");
      if (!read.ok()) return read.status();
      dd = *read;
    }
    plant = {*a, *b, *c, dd, ts};
  } else {
    if (!(std::isfinite(axis.mass()) && axis.mass() > 0.0)) {
      return InvalidArgument(field + ".mass", Num(axis.mass()) + " is not positive");
    }
    if (!(std::isfinite(axis.damping()) && axis.damping() >= 0.0)) {
      return InvalidArgument(field + ".damping",
                             Num(axis.damping()) + " is negative or not finite");
    }
    if (!(std::isfinite(axis.stiffness()) && axis.stiffness() >= 0.0)) {
      return InvalidArgument(field + ".stiffness",
                             Num(axis.stiffness()) + " is negative or not finite");
    }
    auto rigid = ProcessSensitivity::RigidBody(axis.mass(), axis.damping(), axis.stiffness(), ts);
    if (!rigid.ok()) return rigid.status().WithFieldPrefix(field);
    plant = *rigid;
  }
  std::optional<lti::BiquadCascade> feedback;
  if (axis.has_feedback()) {
    v1::DiscreteFilter k = axis.feedback();
    if (k.sample_time_s() == 0.0) k.set_sample_time_s(ts);
    auto cascade = lti::FromProto(k);
    if (!cascade.ok()) return cascade.status().WithFieldPrefix(field + ".feedback");
    feedback = *cascade;
  }
  return ProcessSensitivity::Create(std::move(plant), std::move(feedback), field);
}

std::string ChannelName(const google::protobuf::RepeatedPtrField<std::string>& names, int i,
                        const char* fallback) {
  return i < names.size() ? names[i] : fallback + std::to_string(i);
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
void FillSolverSummary(const nlp::Summary& summary, v1::IlcResult* result) {
  v1::SolverSummary* s = result->mutable_solver();
  s->set_solver("ipopt");
  s->set_termination(nlp::TerminationName(summary.termination));
  s->set_message(summary.message);
  s->set_iterations(summary.iterations);
  s->set_objective(summary.objective);
  s->set_primal_residual(summary.constraint_violation);
  s->set_dual_residual(summary.dual_infeasibility);
  s->set_setup_time_s(summary.setup_time_s);
  s->set_solve_time_s(summary.solve_time_s);
  s->set_full_report(summary.FullReport());
  if (!summary.IsSolutionUsable()) {
    result->set_feasible(false);
    result->set_explanation("the constrained update (Ipopt) ended " +
                            std::string(nlp::TerminationName(summary.termination)) + ": " +
                            summary.message);
  }
}

}  // namespace

Status Design(const v1::IlcRequest& request, v1::IlcResult* result) {
  result->Clear();
  const double ts = request.sample_time_s();
  if (!(std::isfinite(ts) && ts > 0.0))
    return InvalidArgument("sample_time_s", Num(ts) + " is not positive");
  const int n = request.model().axes_size();
  if (n < 1) return InvalidArgument("model.axes", "no axis: give one model per output/input pair");
  for (const auto& [names, field] : {std::pair{&request.output_names(), "output_names"},
                                     std::pair{&request.input_names(), "input_names"}}) {
    if (!names->empty() && names->size() != n) {
      return InvalidArgument(
          field, std::to_string(names->size()) + " names for " + std::to_string(n) + " axes");
    }
  }
  // Modes and options.
  const std::string mode = request.mode().empty() ? "basis" : request.mode();
  if (mode != "basis" && mode != "lifted") {
    return InvalidArgument("mode", "'" + mode + "' is not basis or lifted");
  }
  const std::string structure_name = request.structure().empty() ? "diagonal" : request.structure();
  if (structure_name != "diagonal" && structure_name != "full") {
    return InvalidArgument("structure", "'" + structure_name + "' is not diagonal or full");
  }
  const Structure structure = structure_name == "full" ? Structure::kFull : Structure::kDiagonal;
  const std::string differentiator_name =
      request.differentiator().empty() ? "multirate_zoh" : request.differentiator();
  if (differentiator_name != "multirate_zoh" && differentiator_name != "backward") {
    return InvalidArgument("differentiator",
                           "'" + differentiator_name + "' is not multirate_zoh or backward");
  }
  const Differentiator differentiator =
      differentiator_name == "backward" ? Differentiator::kBackward : Differentiator::kMultirateZoh;
  std::vector<int> orders;
  std::vector<std::string> basis_names;
  for (int b = 0; b < request.basis_size(); ++b) {
    auto order = BasisOrder(request.basis(b));
    if (!order.ok()) return InvalidArgument(Index("basis", b), order.status().message());
    for (int seen : orders) {
      if (seen == *order)
        return InvalidArgument(Index("basis", b), "'" + request.basis(b) + "' is given twice");
    }
    orders.push_back(*order);
    basis_names.push_back(request.basis(b));
  }
  if (orders.empty()) {
    orders = {2};
    basis_names = {"acceleration"};
  }

  // Reference: [output][k][m].
  const v1::IlcReference& ref = request.reference();
  const int samples = static_cast<int>(ref.samples());
  const int ref_orders = static_cast<int>(ref.orders());
  if (samples < 1) return InvalidArgument("reference.samples", "0: no samples");
  if (ref_orders < 1) return InvalidArgument("reference.orders", "0: at least r itself is needed");
  if (ref.data_size() != static_cast<int64_t>(n) * samples * ref_orders) {
    return InvalidArgument("reference.data", std::to_string(ref.data_size()) + " values for " +
                                                 std::to_string(n) + " outputs x " +
                                                 std::to_string(samples) + " samples x " +
                                                 std::to_string(ref_orders) + " orders");
  }
  if (Status s = CheckFinite(ref.data(), "reference.data"); !s.ok()) return s;
  std::vector<ReferenceSamples> reference;
  for (int o = 0; o < n; ++o) {
    reference.push_back(
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            ref.data().data() + static_cast<int64_t>(o) * samples * ref_orders, samples,
            ref_orders));
  }

  // Weights, model, limits.
  Weights weights;
  {
    auto we = ReadWeight(request.weights().error(), n, 1.0, true, "weights.error");
    if (!we.ok()) return we.status();
    auto wff = ReadWeight(request.weights().feedforward(), n, 0.0, false, "weights.feedforward");
    if (!wff.ok()) return wff.status();
    auto wdff = ReadWeight(request.weights().feedforward_change(), n, 0.0, false,
                           "weights.feedforward_change");
    if (!wdff.ok()) return wdff.status();
    weights = {*we, *wff, *wdff, {}, {}};
    const int bases = static_cast<int>(orders.size());
    for (const auto& [values, field, target] :
         {std::tuple{&request.weights().feedforward_per_basis(), "weights.feedforward_per_basis",
                     &weights.feedforward_basis},
          std::tuple{&request.weights().feedforward_change_per_basis(),
                     "weights.feedforward_change_per_basis", &weights.feedforward_change_basis}}) {
      if (values->empty()) continue;
      if (values->size() != bases) {
        return InvalidArgument(field, std::to_string(values->size()) + " values for " +
                                          std::to_string(bases) + " bases");
      }
      auto w = ReadWeight(*values, bases, 0.0, false, field);
      if (!w.ok()) return w.status();
      *target = *w;
    }
  }
  std::vector<ProcessSensitivity> model;
  for (int i = 0; i < n; ++i) {
    auto axis = ReadAxis(request.model().axes(i), ts, Index("model.axes", i));
    if (!axis.ok()) return axis.status();
    model.push_back(std::move(*axis));
  }
  BasisUpdateOptions options;
  if (!request.limits().max_abs().empty()) {
    if (request.limits().max_abs_size() != n) {
      return InvalidArgument("limits.max_abs", std::to_string(request.limits().max_abs_size()) +
                                                   " values for " + std::to_string(n) + " inputs");
    }
    options.max_abs_input.resize(n);
    for (int i = 0; i < n; ++i) {
      const double v = request.limits().max_abs(i);
      if (!(std::isfinite(v) && v > 0.0))
        return InvalidArgument(Index("limits.max_abs", i), Num(v) + " is not positive");
      options.max_abs_input[i] = v;
    }
  }
  const bool evaluate_only = !request.has_error();
  Eigen::MatrixXd error;
  if (!evaluate_only) {
    auto e = ReadMatrix(request.error(), n, samples, "error");
    if (!e.ok()) return e.status();
    error = *e;
  }
  std::ostringstream report;
  report << "ilc update (" << mode << " mode), " << n << (n == 1 ? " axis" : " axes")
         << ", N = " << samples << " samples at T_s = " << ts << " s\n";
  for (int o = 0; o < n && !evaluate_only; ++o)
    result->add_error_rms(Rms(error.row(o).transpose()));

  if (mode == "lifted") {
    if (evaluate_only)
      return InvalidArgument("error", "absent: lifted mode needs the error of trial j");
    Eigen::MatrixXd f_j = Eigen::MatrixXd::Zero(n, samples);
    if (request.has_feedforward()) {
      auto f = ReadMatrix(request.feedforward(), n, samples, "feedforward");
      if (!f.ok()) return f.status();
      f_j = *f;
    }
    const double tol =
        request.band_tolerance() == 0.0 ? kDefaultBandTolerance : request.band_tolerance();
    if (!(std::isfinite(tol) && tol > 0.0 && tol < 1.0)) {
      return InvalidArgument("band_tolerance", Num(tol) + " is not in (0, 1)");
    }
    LiftedOptions lifted_options;
    lifted_options.max_abs_input = options.max_abs_input;
    auto lifted = UpdateLifted(model, weights, f_j, error, tol, lifted_options);
    if (!lifted.ok()) return lifted.status();
    WriteMatrix(lifted->feedforward, result->mutable_feedforward());
    WriteMatrix(lifted->predicted_error, result->mutable_predicted_error());
    result->set_convergence_value(lifted->convergence_value);
    result->set_monotonic(lifted->convergence_value < 1.0);
    result->set_feasible(true);
    if (lifted->constrained) {
      FillSolverSummary(lifted->summary, result);
      report << "actuator limits: box-constrained QP by Ipopt: " << lifted->summary.BriefReport()
             << "\n";
    }
    result->set_rank(static_cast<uint32_t>(n * samples));
    for (int o = 0; o < n; ++o) {
      result->add_predicted_error_rms(Rms(lifted->predicted_error.row(o).transpose()));
    }
    report << "lifted norm-optimal ILC (M 1.12), CHOLMOD on banded M, bandwidth";
    for (int b : lifted->bandwidth) report << " " << b;
    report << " samples\n";
  } else {
    auto basis = MakeBasisFunctions(reference, orders, differentiator, ts);
    if (!basis.ok()) return basis.status();
    const std::vector<ParameterIndex> parameters =
        Parameterization(structure, n, static_cast<int>(orders.size()));
    const int count = static_cast<int>(parameters.size());
    Eigen::VectorXd theta_j = Eigen::VectorXd::Zero(count);
    if (!request.theta().empty()) {
      if (request.theta_size() != count) {
        return InvalidArgument("theta", std::to_string(request.theta_size()) + " values for " +
                                            std::to_string(count) + " parameters (" +
                                            structure_name + " structure)");
      }
      if (Status s = CheckFinite(request.theta(), "theta"); !s.ok()) return s;
      theta_j = Eigen::Map<const Eigen::VectorXd>(request.theta().data(), count);
    }
    Eigen::VectorXd theta = theta_j;
    Eigen::MatrixXd feedforward;
    if (evaluate_only) {
      feedforward = Feedforward(parameters, *basis, n, theta_j);
      report << "evaluation of theta_j (no error given: no update)\n";
      result->set_feasible(true);
    } else {
      auto update = UpdateParameters(parameters, *basis, model, weights, theta_j, error, options);
      if (!update.ok()) return update.status();
      theta = update->theta;
      feedforward = update->feedforward;
      WriteMatrix(update->predicted_error, result->mutable_predicted_error());
      for (int o = 0; o < n; ++o) {
        result->add_predicted_error_rms(Rms(update->predicted_error.row(o).transpose()));
      }
      result->set_convergence_value(update->convergence_value);
      result->set_monotonic(update->convergence_value < 1.0);
      result->set_rank(static_cast<uint32_t>(update->rank));
      result->set_feasible(true);
      if (update->convergence_value >= 1.0) {
        result->add_warnings("(5.38) = " + Num(update->convergence_value) +
                             " >= 1: monotonic convergence is not guaranteed for these weights");
      }
      if (update->rank < count) {
        std::string idle;
        for (int p = 0; p < count; ++p) {
          const ParameterIndex& at = parameters[p];
          if (basis->psi[at.output].col(at.basis).isZero(0.0)) {
            idle += (idle.empty() ? "" : ", ") + basis_names[at.basis] + "[" +
                    ChannelName(request.input_names(), at.input, "u") + "<-" +
                    ChannelName(request.output_names(), at.output, "y") + "]";
          }
        }
        result->add_warnings(
            "rank " + std::to_string(update->rank) + " < " + std::to_string(count) +
            " parameters: the unexcited ones keep their value" +
            (idle.empty() ? std::string() : " (zero basis functions: " + idle + ")"));
      }
      if (update->constrained) {
        FillSolverSummary(update->summary, result);
        report << "actuator limits: constrained QP by Ipopt: " << update->summary.BriefReport()
               << "\n";
      }
      report << "(5.38) convergence value " << update->convergence_value
             << (update->convergence_value < 1.0 ? " < 1: monotonic" : " >= 1: NOT monotonic")
             << ", normal matrix rank " << update->rank << "/" << count << "\n";
    }
    WriteMatrix(feedforward, result->mutable_feedforward());
    // theta_{j+1} with names and physical units.
    for (int p = 0; p < count; ++p) {
      const ParameterIndex& at = parameters[p];
      const std::string in = ChannelName(request.input_names(), at.input, "u");
      const std::string out = ChannelName(request.output_names(), at.output, "y");
      const std::string in_unit =
          at.input < request.input_units_size() ? request.input_units(at.input) : "[" + in + "]";
      const std::string out_unit = at.output < request.output_units_size()
                                       ? request.output_units(at.output)
                                       : "[" + out + "]";
      v1::IlcParameter* parameter = result->add_parameters();
      parameter->set_basis(basis_names[at.basis]);
      parameter->set_input(in);
      parameter->set_output(out);
      parameter->set_name(basis_names[at.basis] + "[" + in + "<-" + out + "]");
      parameter->set_value(theta[p]);
      parameter->set_unit(ParameterUnit(in_unit, out_unit, orders[at.basis]));
      result->add_theta(theta[p]);
      report << "  " << std::left << std::setw(28) << parameter->name() << std::right
             << std::setw(16) << std::setprecision(8) << theta[p] << "  " << parameter->unit()
             << "\n";
    }
    // Psi, row o * n_basis + b.
    Eigen::MatrixXd psi(n * static_cast<int>(orders.size()), samples);
    for (int o = 0; o < n; ++o) {
      for (size_t b = 0; b < orders.size(); ++b) {
        psi.row(o * static_cast<int>(orders.size()) + static_cast<int>(b)) =
            basis->psi[o].col(static_cast<Eigen::Index>(b)).transpose();
        result->add_basis_function_names(basis_names[b] + "(" +
                                         ChannelName(request.output_names(), o, "y") + ")");
      }
    }
    WriteMatrix(psi, result->mutable_basis_functions());
    report << "basis functions by the " << differentiator_name << " differentiator ("
           << (differentiator == Differentiator::kBackward ? "M 4.12" : "M 4.31") << "), "
           << structure_name << " structure ("
           << (structure == Structure::kFull ? "M 5.44" : "M 5.43") << ")\n";
  }
  for (int o = 0; o < result->error_rms_size(); ++o) {
    report << "  RMS e_j(" << ChannelName(request.output_names(), o, "y") << ") "
           << result->error_rms(o) << "  predicted e_j+1 " << result->predicted_error_rms(o)
           << "\n";
  }
  for (const std::string& w : result->warnings()) report << "warning: " << w << "\n";
  result->set_report(report.str());
  return {};
}

}  // namespace servotune::ilc
