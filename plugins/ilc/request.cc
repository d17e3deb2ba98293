// Reading and validating an IlcRequest (request.h).
#include "request.h"

#include <cmath>
#include <tuple>

#include "defaults.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/request_defaults.h"
#include "servotune/sdk/text.h"

namespace servotune::ilc {
namespace {

Status CheckFinite(const google::protobuf::RepeatedField<double>& values,
                   const std::string& field) {
  for (int i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return InvalidArgument(Indexed(field, i), Number(values[i]) + " is not finite");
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
  return ReadRealMatrix(m, field);
}

// A weight: empty (the default), one value (times I) or one per channel.
StatusOr<Eigen::VectorXd> ReadWeight(const google::protobuf::RepeatedField<double>& w, int n,
                                     const Default<double>& fallback, bool positive,
                                     const std::string& field) {
  if (w.empty()) return Eigen::VectorXd(Eigen::VectorXd::Constant(n, fallback.value));
  if (w.size() != 1 && w.size() != n) {
    return InvalidArgument(field,
                           std::to_string(w.size()) + " values: give 1 or " + std::to_string(n));
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    const double v = w[w.size() == 1 ? 0 : i];
    if (!std::isfinite(v) || v < 0.0 || (positive && v == 0.0)) {
      return InvalidArgument(
          Indexed(field, w.size() == 1 ? 0 : i),
          Number(v) + (positive ? " is not positive" : " is negative or not finite"));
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
      return InvalidArgument(field + ".mass", Number(axis.mass()) + " is not positive");
    }
    if (!(std::isfinite(axis.damping()) && axis.damping() >= 0.0)) {
      return InvalidArgument(field + ".damping",
                             Number(axis.damping()) + " is negative or not finite");
    }
    if (!(std::isfinite(axis.stiffness()) && axis.stiffness() >= 0.0)) {
      return InvalidArgument(field + ".stiffness",
                             Number(axis.stiffness()) + " is negative or not finite");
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

// mode, structure, differentiator and the bases.
Status ReadOptions(const v1::IlcRequest& request, IlcInput* in) {
  const RequestDefaults& d = kDefaults;
  in->mode = OrDefault(request.mode(), d.mode);
  if (in->mode != "basis" && in->mode != "lifted") {
    return InvalidArgument("mode", "'" + in->mode + "' is not basis or lifted");
  }
  in->structure_name = OrDefault(request.structure(), d.structure);
  if (in->structure_name != "diagonal" && in->structure_name != "full") {
    return InvalidArgument("structure", "'" + in->structure_name + "' is not diagonal or full");
  }
  in->structure = in->structure_name == "full" ? Structure::kFull : Structure::kDiagonal;
  in->differentiator_name = OrDefault(request.differentiator(), d.differentiator);
  if (in->differentiator_name != "multirate_zoh" && in->differentiator_name != "backward") {
    return InvalidArgument("differentiator",
                           "'" + in->differentiator_name + "' is not multirate_zoh or backward");
  }
  in->differentiator = in->differentiator_name == "backward" ? Differentiator::kBackward
                                                             : Differentiator::kMultirateZoh;
  for (int b = 0; b < request.basis_size(); ++b) {
    auto order = BasisOrder(request.basis(b));
    if (!order.ok()) return InvalidArgument(Indexed("basis", b), order.status().message());
    for (int seen : in->orders) {
      if (seen == *order)
        return InvalidArgument(Indexed("basis", b), "'" + request.basis(b) + "' is given twice");
    }
    in->orders.push_back(*order);
    in->basis_names.push_back(request.basis(b));
  }
  if (in->orders.empty()) {
    in->basis_names = {std::string(d.basis.value)};
    auto order = BasisOrder(in->basis_names[0]);
    if (!order.ok()) return order.status();
    in->orders = {*order};
  }
  return Status::Ok();
}

// The reference: [output][k][m].
Status ReadReference(const v1::IlcRequest& request, IlcInput* in) {
  const v1::IlcReference& ref = request.reference();
  in->samples = static_cast<int>(ref.samples());
  const int ref_orders = static_cast<int>(ref.orders());
  if (in->samples < 1) return InvalidArgument("reference.samples", "0: no samples");
  if (ref_orders < 1) return InvalidArgument("reference.orders", "0: at least r itself is needed");
  if (ref.data_size() != static_cast<int64_t>(in->n) * in->samples * ref_orders) {
    return InvalidArgument("reference.data", std::to_string(ref.data_size()) + " values for " +
                                                 std::to_string(in->n) + " outputs x " +
                                                 std::to_string(in->samples) + " samples x " +
                                                 std::to_string(ref_orders) + " orders");
  }
  if (Status s = CheckFinite(ref.data(), "reference.data"); !s.ok()) return s;
  for (int o = 0; o < in->n; ++o) {
    in->reference.push_back(
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            ref.data().data() + static_cast<int64_t>(o) * in->samples * ref_orders, in->samples,
            ref_orders));
  }
  return Status::Ok();
}

Status ReadWeights(const v1::IlcRequest& request, IlcInput* in) {
  const RequestDefaults& d = kDefaults;
  const int n = in->n;
  auto we = ReadWeight(request.weights().error(), n, d.error_weight, true, "weights.error");
  if (!we.ok()) return we.status();
  auto wff = ReadWeight(request.weights().feedforward(), n, d.feedforward_weight, false,
                        "weights.feedforward");
  if (!wff.ok()) return wff.status();
  auto wdff = ReadWeight(request.weights().feedforward_change(), n, d.feedforward_change_weight,
                         false, "weights.feedforward_change");
  if (!wdff.ok()) return wdff.status();
  in->weights = {*we, *wff, *wdff, {}, {}};
  const int bases = static_cast<int>(in->orders.size());
  for (const auto& [values, field, target] :
       {std::tuple{&request.weights().feedforward_per_basis(), "weights.feedforward_per_basis",
                   &in->weights.feedforward_basis},
        std::tuple{&request.weights().feedforward_change_per_basis(),
                   "weights.feedforward_change_per_basis",
                   &in->weights.feedforward_change_basis}}) {
    if (values->empty()) continue;
    if (values->size() != bases) {
      return InvalidArgument(field, std::to_string(values->size()) + " values for " +
                                        std::to_string(bases) + " bases");
    }
    auto w = ReadWeight(*values, bases, d.per_basis_weight, false, field);
    if (!w.ok()) return w.status();
    *target = *w;
  }
  return Status::Ok();
}

// The model per axis, the actuator limits and the trial's error.
Status ReadModel(const v1::IlcRequest& request, IlcInput* in) {
  const int n = in->n;
  for (int i = 0; i < n; ++i) {
    auto axis = ReadAxis(request.model().axes(i), in->sample_time_s, Indexed("model.axes", i));
    if (!axis.ok()) return axis.status();
    in->model.push_back(std::move(*axis));
  }
  if (!request.limits().max_abs().empty()) {
    if (request.limits().max_abs_size() != n) {
      return InvalidArgument("limits.max_abs", std::to_string(request.limits().max_abs_size()) +
                                                   " values for " + std::to_string(n) + " inputs");
    }
    in->options.max_abs_input.resize(n);
    for (int i = 0; i < n; ++i) {
      const double v = request.limits().max_abs(i);
      if (!(std::isfinite(v) && v > 0.0))
        return InvalidArgument(Indexed("limits.max_abs", i), Number(v) + " is not positive");
      in->options.max_abs_input[i] = v;
    }
  }
  in->evaluate_only = !request.has_error();
  if (!in->evaluate_only) {
    auto e = ReadMatrix(request.error(), n, in->samples, "error");
    if (!e.ok()) return e.status();
    in->error = *e;
  }
  return Status::Ok();
}

}  // namespace

StatusOr<IlcInput> ReadRequest(const v1::IlcRequest& request) {
  IlcInput in;
  in.sample_time_s = request.sample_time_s();
  if (!(std::isfinite(in.sample_time_s) && in.sample_time_s > 0.0))
    return InvalidArgument("sample_time_s", Number(in.sample_time_s) + " is not positive");
  in.n = request.model().axes_size();
  if (in.n < 1)
    return InvalidArgument("model.axes", "no axis: give one model per output/input pair");
  for (const auto& [names, field] : {std::pair{&request.output_names(), "output_names"},
                                     std::pair{&request.input_names(), "input_names"}}) {
    if (!names->empty() && names->size() != in.n) {
      return InvalidArgument(
          field, std::to_string(names->size()) + " names for " + std::to_string(in.n) + " axes");
    }
  }
  if (Status s = ReadOptions(request, &in); !s.ok()) return s;
  if (Status s = ReadReference(request, &in); !s.ok()) return s;
  if (Status s = ReadWeights(request, &in); !s.ok()) return s;
  if (Status s = ReadModel(request, &in); !s.ok()) return s;
  return in;
}

StatusOr<Eigen::MatrixXd> ReadLiftedFeedforward(const v1::IlcRequest& request, const IlcInput& in) {
  if (!request.has_feedforward()) return Eigen::MatrixXd(Eigen::MatrixXd::Zero(in.n, in.samples));
  return ReadMatrix(request.feedforward(), in.n, in.samples, "feedforward");
}

StatusOr<double> ReadBandTolerance(const v1::IlcRequest& request) {
  return CheckedOrDefault(request.band_tolerance(), kDefaults.band_tolerance, "is not in (0, 1)",
                          [](double v) { return v > 0.0 && v < 1.0; });
}

StatusOr<Eigen::VectorXd> ReadTheta(const v1::IlcRequest& request, const IlcInput& in, int count) {
  if (request.theta().empty()) return Eigen::VectorXd(Eigen::VectorXd::Zero(count));
  if (request.theta_size() != count) {
    return InvalidArgument("theta", std::to_string(request.theta_size()) + " values for " +
                                        std::to_string(count) + " parameters (" +
                                        in.structure_name + " structure)");
  }
  if (Status s = CheckFinite(request.theta(), "theta"); !s.ok()) return s;
  return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(request.theta().data(), count));
}

}  // namespace servotune::ilc
