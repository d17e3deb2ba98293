#include "simulated_machine.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>

#include "servotune/sdk/lti/filters.h"
#include "servotune/sdk/lti/state_space.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/sdk/text.h"

namespace servotune::sim {
namespace {

// A value as the simulator's messages quote it: printf's 17 significant digits ("-0.2" reads
// "-0.20000000000000001", NaN "nan"), unlike the sdk's shortest Number.
std::string Num(double v) { return Format("%.17g", v); }

// The move polynomial p(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 on [0, 1] (zero velocity,
// acceleration and jerk at both ends) and its derivatives.
double MoveShape(double tau, int order) {
  static const double kCoefficients[8] = {0, 0, 0, 0, 35, -84, 70, -20};
  double value = 0.0;
  for (int power = order; power <= 7; ++power) {
    double c = kCoefficients[power];
    for (int d = 0; d < order; ++d) c *= power - d;
    value += c * std::pow(tau, power - order);
  }
  return value;
}

}  // namespace

StatusOr<std::optional<lti::BiquadCascade>> FeedbackController(const v1::IlcSimFeedback& k,
                                                               double sample_time_s) {
  if (k.kp() == 0.0 && k.ki() == 0.0 && k.kd() == 0.0) return std::optional<lti::BiquadCascade>();
  lti::PidController pid;
  pid.kp = k.kp();
  pid.ki = k.ki();
  pid.kd = k.kd();
  pid.derivative_lowpass_hz = k.derivative_lowpass_hz();
  auto controller = pid.Discrete(sample_time_s);
  if (!controller.ok()) return controller.status();
  if (k.notch_hz() > 0.0) {
    auto notch = lti::NotchFilter::AtFrequency(k.notch_hz(), k.notch_zeta_num(), k.notch_zeta_den())
                     .Discrete(sample_time_s);
    if (!notch.ok()) return notch.status().WithFieldPrefix("notch");
    auto series = lti::Series(*controller, *notch);
    if (!series.ok()) return series.status();
    controller = *series;
  }
  return std::optional<lti::BiquadCascade>(*controller);
}

StatusOr<SimulatedMachine> SimulatedMachine::Create(const v1::IlcSimPlant& plant) {
  const double ts = plant.sample_time_s();
  if (!(std::isfinite(ts) && ts > 0.0)) {
    return InvalidArgument("sample_time_s", Num(ts) + " is not positive");
  }
  const int ny = plant.outputs_size(), nu = plant.inputs_size();
  if (ny < 1) return InvalidArgument("outputs", "no outputs");
  if (nu != ny) {
    return InvalidArgument("inputs", std::to_string(nu) + " inputs for " + std::to_string(ny) +
                                         " outputs: the plant must be square");
  }
  if (plant.modes_size() < 1) return InvalidArgument("modes", "no modes");
  const int nm = plant.modes_size();
  lti::StateSpace continuous;
  continuous.A = Eigen::MatrixXd::Zero(2 * nm, 2 * nm);
  continuous.B = Eigen::MatrixXd::Zero(2 * nm, nu);
  continuous.C = Eigen::MatrixXd::Zero(ny, 2 * nm);
  continuous.D = Eigen::MatrixXd::Zero(ny, nu);
  Eigen::MatrixXd c_rate = Eigen::MatrixXd::Zero(ny, 2 * nm);
  for (int i = 0; i < nm; ++i) {
    const v1::IlcSimMode& mode = plant.modes(i);
    const std::string field = Indexed("modes", i);
    if (!(std::isfinite(mode.omega_hz()) && mode.omega_hz() >= 0.0)) {
      return InvalidArgument(field + ".omega_hz",
                             Num(mode.omega_hz()) + " is negative or not finite");
    }
    if (!(std::isfinite(mode.zeta()) && mode.zeta() >= 0.0)) {
      return InvalidArgument(field + ".zeta", Num(mode.zeta()) + " is negative or not finite");
    }
    if (mode.b_size() != nu) {
      return InvalidArgument(field + ".b", std::to_string(mode.b_size()) + " values for " +
                                               std::to_string(nu) + " inputs");
    }
    if (mode.c_size() != ny) {
      return InvalidArgument(field + ".c", std::to_string(mode.c_size()) + " values for " +
                                               std::to_string(ny) + " outputs");
    }
    // Modal coordinate q_i: q'' = -w^2 q - 2 zeta w q' + b u, y += c q.
    const double w = 2.0 * std::numbers::pi * mode.omega_hz();
    continuous.A(2 * i, 2 * i + 1) = 1.0;
    continuous.A(2 * i + 1, 2 * i) = -w * w;
    continuous.A(2 * i + 1, 2 * i + 1) = -2.0 * mode.zeta() * w;
    for (int u = 0; u < nu; ++u) {
      if (!std::isfinite(mode.b(u))) return InvalidArgument(Indexed(field + ".b", u), "not finite");
      continuous.B(2 * i + 1, u) = mode.b(u);
    }
    for (int y = 0; y < ny; ++y) {
      if (!std::isfinite(mode.c(y))) return InvalidArgument(Indexed(field + ".c", y), "not finite");
      continuous.C(y, 2 * i) = mode.c(y);
      c_rate(y, 2 * i + 1) = mode.c(y);
    }
  }
  auto fine = lti::ZohDiscretize(continuous, ts / kFineSteps);
  if (!fine.ok()) return fine.status();

  SimulatedMachine machine;
  machine.plant_ = plant;
  machine.a_fine_ = fine->A;
  machine.b_fine_ = fine->B;
  machine.c_ = fine->C;
  machine.c_rate_ = std::move(c_rate);
  if (plant.feedback_size() != 0 && plant.feedback_size() != ny) {
    return InvalidArgument("feedback", std::to_string(plant.feedback_size()) + " controllers for " +
                                           std::to_string(ny) + " axes");
  }
  for (int i = 0; i < ny; ++i) {
    if (i >= plant.feedback_size()) {
      machine.feedback_.emplace_back();
      continue;
    }
    auto k = FeedbackController(plant.feedback(i), ts);
    if (!k.ok()) return k.status().WithFieldPrefix(Indexed("feedback", i));
    machine.feedback_.push_back(*k);
  }
  const v1::IlcSimReference& ref = plant.reference();
  if (!(std::isfinite(ref.trial_length_s()) && ref.trial_length_s() >= ts)) {
    return InvalidArgument("reference.trial_length_s",
                           Num(ref.trial_length_s()) + " is shorter than one sample");
  }
  machine.samples_ = static_cast<int>(std::lround(ref.trial_length_s() / ts));
  for (int m = 0; m < ref.moves_size(); ++m) {
    const v1::IlcSimMove& move = ref.moves(m);
    const std::string field = Indexed("reference.moves", m);
    if (static_cast<int>(move.output()) >= ny) {
      return InvalidArgument(field + ".output",
                             std::to_string(move.output()) + " is not below " + std::to_string(ny));
    }
    if (!(std::isfinite(move.duration_s()) && move.duration_s() > 0.0)) {
      return InvalidArgument(field + ".duration_s", Num(move.duration_s()) + " is not positive");
    }
    if (!(std::isfinite(move.start_s()) && move.start_s() >= 0.0)) {
      return InvalidArgument(field + ".start_s", Num(move.start_s()) + " is negative");
    }
    if (!std::isfinite(move.distance())) return InvalidArgument(field + ".distance", "not finite");
    // The trial must see the whole move (and the error settle after it), so it ends in the trial.
    const double end_s = move.start_s() + move.duration_s();
    if (end_s > ref.trial_length_s()) {
      return InvalidArgument(field + ".duration_s",
                             Num(move.duration_s()) + ": the move starting at " +
                                 Num(move.start_s()) + " s ends at " + Num(end_s) +
                                 " s, after reference.trial_length_s " + Num(ref.trial_length_s()) +
                                 " s");
    }
  }
  const v1::IlcSimUpdateModel& um = plant.update_model();
  if (um.masses_size() != ny) {
    return InvalidArgument(
        "update_model.masses",
        std::to_string(um.masses_size()) + " masses for " + std::to_string(ny) + " axes");
  }
  for (int i = 0; i < ny; ++i) {
    if (!(std::isfinite(um.masses(i)) && um.masses(i) > 0.0)) {
      return InvalidArgument(Indexed("update_model.masses", i),
                             Num(um.masses(i)) + " is not positive and finite");
    }
    for (const auto& [values, field] : {std::pair{&um.dampings(), "update_model.dampings"},
                                        std::pair{&um.stiffnesses(), "update_model.stiffnesses"}}) {
      if (!values->empty() && !(std::isfinite((*values)[i]) && (*values)[i] >= 0.0)) {
        return InvalidArgument(Indexed(field, i), Num((*values)[i]) + " is negative or not finite");
      }
    }
  }
  if (!um.dampings().empty() && um.dampings_size() != ny) {
    return InvalidArgument(
        "update_model.dampings",
        std::to_string(um.dampings_size()) + " values for " + std::to_string(ny) + " axes");
  }
  if (!um.stiffnesses().empty() && um.stiffnesses_size() != ny) {
    return InvalidArgument(
        "update_model.stiffnesses",
        std::to_string(um.stiffnesses_size()) + " values for " + std::to_string(ny) + " axes");
  }
  return machine;
}

double SimulatedMachine::Reference(int output, double t, int order) const {
  double r = 0.0;
  for (const v1::IlcSimMove& move : plant_.reference().moves()) {
    if (static_cast<int>(move.output()) != output) continue;
    const double tau = (t - move.start_s()) / move.duration_s();
    if (tau <= 0.0) continue;
    if (tau >= 1.0) {
      if (order == 0) r += move.distance();
      continue;
    }
    r += move.distance() * MoveShape(tau, order) / std::pow(move.duration_s(), order);
  }
  return r;
}

StatusOr<TrialOutcome> SimulatedMachine::Run(const Eigen::MatrixXd& feedforward) const {
  const int ny = outputs(), nu = inputs(), n = samples_;
  if (feedforward.rows() != nu || feedforward.cols() != n) {
    return InvalidArgument("feedforward", std::to_string(feedforward.rows()) + " x " +
                                              std::to_string(feedforward.cols()) + " is not " +
                                              std::to_string(nu) + " x " + std::to_string(n));
  }
  const double ts = sample_time_s(), h = ts / kFineSteps;
  std::vector<std::optional<lti::CascadeFilterState>> k(ny);
  for (int i = 0; i < ny; ++i) {
    if (feedback_[i]) k[i].emplace(*feedback_[i]);
  }
  TrialOutcome out;
  out.error.resize(ny, n);
  out.rate_error.resize(ny, n);
  out.continuous_error.resize(ny, static_cast<Eigen::Index>(n) * kFineSteps);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(a_fine_.rows()), next(a_fine_.rows());
  Eigen::VectorXd u(nu), y(ny);
  for (int step = 0; step < n; ++step) {
    out.rate_error.col(step).noalias() = -c_rate_ * x;
    for (int i = 0; i < ny; ++i) out.rate_error(i, step) += Reference(i, step * ts, 1);
    y.noalias() = c_ * x;
    u = feedforward.col(step);
    for (int i = 0; i < ny; ++i) {
      const double e = Reference(i, step * ts, 0) - y[i];
      out.error(i, step) = e;
      if (k[i]) u[i] += k[i]->Step(e);
    }
    // The held u over [k T_s, (k+1) T_s), exactly, with e(t) at the fine points.
    for (int l = 0; l < kFineSteps; ++l) {
      const Eigen::Index at = static_cast<Eigen::Index>(step) * kFineSteps + l;
      y.noalias() = c_ * x;
      for (int i = 0; i < ny; ++i) {
        out.continuous_error(i, at) = Reference(i, step * ts + l * h, 0) - y[i];
      }
      next.noalias() = a_fine_ * x + b_fine_ * u;
      x.swap(next);
    }
  }
  for (int i = 0; i < ny; ++i) {
    out.rms_continuous.push_back(std::sqrt(out.continuous_error.row(i).squaredNorm() /
                                           static_cast<double>(out.continuous_error.cols())));
    out.rms_on_sample.push_back(std::sqrt(out.error.row(i).squaredNorm() / n));
  }
  return out;
}

v1::IlcRequest SimulatedMachine::BaseRequest(int orders) const {
  v1::IlcRequest request;
  request.set_sample_time_s(sample_time_s());
  *request.mutable_output_names() = plant_.outputs();
  *request.mutable_input_names() = plant_.inputs();
  *request.mutable_output_units() = plant_.output_units();
  *request.mutable_input_units() = plant_.input_units();
  v1::IlcReference* ref = request.mutable_reference();
  ref->set_orders(static_cast<uint32_t>(orders));
  ref->set_samples(static_cast<uint32_t>(samples_));
  ref->mutable_data()->Reserve(outputs() * samples_ * orders);
  for (int o = 0; o < outputs(); ++o) {
    for (int step = 0; step < samples_; ++step) {
      for (int m = 0; m < orders; ++m) ref->add_data(Reference(o, step * sample_time_s(), m));
    }
  }
  const v1::IlcSimUpdateModel& um = plant_.update_model();
  for (int i = 0; i < outputs(); ++i) {
    v1::IlcAxisModel* axis = request.mutable_model()->add_axes();
    axis->set_mass(um.masses(i));
    if (!um.dampings().empty()) axis->set_damping(um.dampings(i));
    if (!um.stiffnesses().empty()) axis->set_stiffness(um.stiffnesses(i));
    if (um.exact_plant()) {
      // G_ii of the plant, ZOH at T_s (the fine model applied kFineSteps times).
      Eigen::MatrixXd a = Eigen::MatrixXd::Identity(a_fine_.rows(), a_fine_.cols());
      Eigen::MatrixXd b = Eigen::MatrixXd::Zero(b_fine_.rows(), 1);
      for (int l = 0; l < kFineSteps; ++l) {
        b = a_fine_ * b + b_fine_.col(i);
        a = a_fine_ * a;
      }
      v1::IlcStateSpace* d = axis->mutable_discrete();
      WriteRealMatrix(a, d->mutable_a());
      WriteRealMatrix(b, d->mutable_b());
      WriteRealMatrix(c_.row(i), d->mutable_c());
    }
    if (feedback_[i]) lti::ToProto(*feedback_[i], axis->mutable_feedback());
  }
  return request;
}

}  // namespace servotune::sim
