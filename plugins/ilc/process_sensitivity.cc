#include "process_sensitivity.h"

#include <cmath>
#include <vector>

namespace servotune::ilc {

StatusOr<ProcessSensitivity> ProcessSensitivity::Create(lti::StateSpace plant,
                                                        std::optional<lti::BiquadCascade> feedback,
                                                        const std::string& field) {
  if (Status s = plant.Validate(field + ".plant"); !s.ok()) return s;
  if (!plant.discrete()) {
    return InvalidArgument(field + ".plant.sample_time_s", "0: the update model must be discrete");
  }
  if (plant.inputs() != 1 || plant.outputs() != 1) {
    return InvalidArgument(field + ".plant", std::to_string(plant.outputs()) + " x " +
                                                 std::to_string(plant.inputs()) +
                                                 ": an axis model is single-input single-output");
  }
  if (feedback) {
    if (Status s = feedback->Validate(field + ".feedback"); !s.ok()) return s;
    if (std::abs(feedback->sample_time_s - plant.sample_time_s) > 1e-12 * plant.sample_time_s) {
      return InvalidArgument(field + ".feedback.sample_time_s",
                             std::to_string(feedback->sample_time_s) +
                                 " differs from the controller's " +
                                 std::to_string(plant.sample_time_s));
    }
    if (plant.D(0, 0) != 0.0) {
      return InvalidArgument(field + ".plant.d", std::to_string(plant.D(0, 0)) +
                                                     ": a plant with feedthrough and feedback "
                                                     "makes an algebraic loop");
    }
  }
  ProcessSensitivity sg;
  sg.plant_ = std::move(plant);
  sg.feedback_ = std::move(feedback);
  return sg;
}

StatusOr<lti::StateSpace> ProcessSensitivity::RigidBody(double mass, double damping,
                                                        double stiffness, double sample_time_s) {
  // x = [q, q'], m q'' + b q' + k q = u.
  lti::StateSpace c;
  c.A = Eigen::Matrix2d{{0.0, 1.0}, {-stiffness / mass, -damping / mass}};
  c.B = Eigen::Vector2d(0.0, 1.0 / mass);
  c.C = Eigen::RowVector2d(1.0, 0.0);
  c.D = Eigen::MatrixXd::Zero(1, 1);
  return lti::ZohDiscretize(c, sample_time_s);
}

void ProcessSensitivity::Apply(const double* u, double* y, Eigen::Index samples) const {
  const Eigen::Index n = plant_.states();
  const Eigen::MatrixXd& a = plant_.A;
  const double d = plant_.D(0, 0);
  std::vector<double> x(n, 0.0), next(n);
  std::optional<lti::CascadeFilterState> k;
  if (feedback_) k.emplace(*feedback_);
  for (Eigen::Index t = 0; t < samples; ++t) {
    double out = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) out += plant_.C(0, i) * x[i];
    // u = u_ff + K (r - y) with r = 0 for the response to u_ff alone.
    const double input = u[t] + (k ? k->Step(-out) : 0.0);
    out += d * input;
    for (Eigen::Index i = 0; i < n; ++i) {
      double s = plant_.B(i, 0) * input;
      for (Eigen::Index j = 0; j < n; ++j) s += a(i, j) * x[j];
      next[i] = s;
    }
    x.swap(next);
    y[t] = out;
  }
}

Eigen::VectorXd ProcessSensitivity::Apply(const Eigen::VectorXd& u) const {
  Eigen::VectorXd y(u.size());
  Apply(u.data(), y.data(), u.size());
  return y;
}

Eigen::VectorXd ProcessSensitivity::ApplyTranspose(const Eigen::VectorXd& v) const {
  Eigen::VectorXd reversed = v.reverse();
  Apply(reversed.data(), reversed.data(), reversed.size());
  return reversed.reverse();
}

Eigen::VectorXd ProcessSensitivity::ImpulseResponse(Eigen::Index samples) const {
  Eigen::VectorXd impulse = Eigen::VectorXd::Zero(samples);
  if (samples > 0) impulse[0] = 1.0;
  return Apply(impulse);
}

}  // namespace servotune::ilc
