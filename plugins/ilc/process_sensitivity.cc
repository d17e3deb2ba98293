#include "process_sensitivity.h"

#include <algorithm>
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
  const lti::StateSpace& p = sg.plant_;
  lti::StateSpace& cl = sg.closed_loop_;
  cl.sample_time_s = p.sample_time_s;
  if (!feedback) {
    cl = p;
  } else {
    // u = u_ff + K (0 - y), y = C_p x_p: A_cl = [[A_p - B_p D_k C_p, B_p C_k], [-B_k C_p, A_k]].
    const lti::StateSpace k = CascadeStateSpace(*feedback);
    const Eigen::Index np = p.states(), nk = k.states();
    cl.A.resize(np + nk, np + nk);
    cl.A.topLeftCorner(np, np) = p.A - p.B * k.D * p.C;
    cl.A.topRightCorner(np, nk) = p.B * k.C;
    cl.A.bottomLeftCorner(nk, np) = -k.B * p.C;
    cl.A.bottomRightCorner(nk, nk) = k.A;
    cl.B = Eigen::MatrixXd::Zero(np + nk, 1);
    cl.B.topRows(np) = p.B;
    cl.C = Eigen::MatrixXd::Zero(1, np + nk);
    cl.C.leftCols(np) = p.C;
    cl.D = p.D;  // 0 (checked above)
  }
  sg.a_rows_ = cl.A;
  return sg;
}

lti::StateSpace CascadeStateSpace(const lti::BiquadCascade& cascade) {
  lti::StateSpace ss;
  ss.A = Eigen::MatrixXd::Zero(0, 0);
  ss.B = Eigen::MatrixXd::Zero(0, 1);
  ss.C = Eigen::MatrixXd::Zero(1, 0);
  ss.D = Eigen::MatrixXd::Constant(1, 1, cascade.gain);
  ss.sample_time_s = cascade.sample_time_s;
  for (const lti::Biquad& q : cascade.sections) {
    const Eigen::Matrix2d a{{-q.a1, 1.0}, {-q.a2, 0.0}};
    const Eigen::Vector2d b(q.b1 - q.a1 * q.b0, q.b2 - q.a2 * q.b0);
    const Eigen::RowVector2d c(1.0, 0.0);
    // Series: previous (A1, B1, C1, D1), then this section (a, b, c, b0).
    const Eigen::Index n = ss.states();
    lti::StateSpace next;
    next.A = Eigen::MatrixXd::Zero(n + 2, n + 2);
    next.A.topLeftCorner(n, n) = ss.A;
    next.A.bottomLeftCorner(2, n) = b * ss.C;
    next.A.bottomRightCorner(2, 2) = a;
    next.B.resize(n + 2, 1);
    next.B.topRows(n) = ss.B;
    next.B.bottomRows(2) = b * ss.D;
    next.C.resize(1, n + 2);
    next.C.leftCols(n) = q.b0 * ss.C;
    next.C.rightCols(2) = c;
    next.D = q.b0 * ss.D;
    next.sample_time_s = ss.sample_time_s;
    ss = std::move(next);
  }
  return ss;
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
  // x[k+1] = A_cl x[k] + B_cl u[k], y[k] = C_cl x[k] + D_cl u[k], in plain loops: the model has a
  // handful of states and this runs once per basis function and sample.
  const Eigen::Index n = closed_loop_.states();
  const double* a = a_rows_.data();
  const double* b = closed_loop_.B.data();
  const double* c = closed_loop_.C.data();
  const double d = closed_loop_.D(0, 0);
  std::vector<double> state(2 * n, 0.0);
  double* x = state.data();
  double* next = x + n;
  for (Eigen::Index t = 0; t < samples; ++t) {
    const double input = u[t];
    double out = d * input;
    for (Eigen::Index i = 0; i < n; ++i) out += c[i] * x[i];
    for (Eigen::Index i = 0; i < n; ++i) {
      const double* row = a + i * n;
      double s = b[i] * input;
      for (Eigen::Index j = 0; j < n; ++j) s += row[j] * x[j];
      next[i] = s;
    }
    std::swap(x, next);
    y[t] = out;
  }
}

void ProcessSensitivity::GramOfColumns(const std::vector<const double*>& inputs,
                                       Eigen::Index samples, const double* e, Eigen::MatrixXd* gram,
                                       Eigen::VectorXd* cross) const {
  // Apply() on all columns at once, state-major (x[i * P + c]) so the inner loops run over the
  // columns and vectorise; each sample's outputs go straight into G'G and G'e.
  const Eigen::Index n = closed_loop_.states();
  const Eigen::Index count = static_cast<Eigen::Index>(inputs.size());
  const double* a = a_rows_.data();
  const double* b = closed_loop_.B.data();
  const double* c = closed_loop_.C.data();
  const double d = closed_loop_.D(0, 0);
  gram->setZero(count, count);
  cross->setZero(count);
  std::vector<double> buffer(2 * n * count + 3 * count, 0.0);
  double* x = buffer.data();
  double* next = x + n * count;
  double* input = next + n * count;
  double* out = input + count;
  double* s = out + count;
  for (Eigen::Index t = 0; t < samples; ++t) {
    for (Eigen::Index k = 0; k < count; ++k) input[k] = inputs[k][t];
    for (Eigen::Index k = 0; k < count; ++k) out[k] = d * input[k];
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < count; ++k) out[k] += c[i] * x[i * count + k];
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index k = 0; k < count; ++k) s[k] = b[i] * input[k];
      for (Eigen::Index j = 0; j < n; ++j) {
        const double aij = a[i * n + j];
        for (Eigen::Index k = 0; k < count; ++k) s[k] += aij * x[j * count + k];
      }
      std::copy(s, s + count, next + i * count);
    }
    std::swap(x, next);
    const double et = e[t];
    for (Eigen::Index p = 0; p < count; ++p) {
      (*cross)[p] += out[p] * et;
      double* column = gram->col(p).data();
      for (Eigen::Index q = 0; q < count; ++q) column[q] += out[p] * out[q];
    }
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
