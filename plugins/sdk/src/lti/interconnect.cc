#include "servotune/sdk/lti/interconnect.h"

#include <cmath>
#include <string>

#include "lti/check.h"

namespace servotune::lti {
namespace {

// The sample time of a connection: equal ones, or the one of the model that has states.
StatusOr<double> JointSampleTime(const StateSpace& a, const StateSpace& b) {
  if (a.states() == 0) return b.sample_time_s;
  if (b.states() == 0) return a.sample_time_s;
  if (Status s = internal::CheckSameSampleTime(a.sample_time_s, b.sample_time_s); !s.ok()) return s;
  return a.sample_time_s;
}

Status SizeError(const std::string& what, int got, int expected) {
  return InvalidArgument(what, std::to_string(got) + " does not match " + std::to_string(expected));
}

Eigen::MatrixXd BlockDiagonal(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(a.rows() + b.rows(), a.cols() + b.cols());
  m.topLeftCorner(a.rows(), a.cols()) = a;
  m.bottomRightCorner(b.rows(), b.cols()) = b;
  return m;
}

}  // namespace

StateSpace StaticGain(const Eigen::MatrixXd& k, double sample_time_s) {
  StateSpace g;
  g.A.resize(0, 0);
  g.B.resize(0, k.cols());
  g.C.resize(k.rows(), 0);
  g.D = k;
  g.sample_time_s = sample_time_s;
  return g;
}

StatusOr<StateSpace> Series(const StateSpace& first, const StateSpace& second) {
  if (first.outputs() != second.inputs())
    return SizeError("second.inputs", second.inputs(), first.outputs());
  StatusOr<double> ts = JointSampleTime(first, second);
  if (!ts.ok()) return ts.status();
  const int n1 = first.states(), n2 = second.states();
  StateSpace s;
  s.sample_time_s = *ts;
  // x1' = A1 x1 + B1 u, x2' = A2 x2 + B2 (C1 x1 + D1 u), y = C2 x2 + D2 (C1 x1 + D1 u).
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = first.A;
  s.A.bottomLeftCorner(n2, n1) = second.B * first.C;
  s.A.bottomRightCorner(n2, n2) = second.A;
  s.B.resize(n1 + n2, first.inputs());
  s.B << first.B, second.B * first.D;
  s.C.resize(second.outputs(), n1 + n2);
  s.C << second.D * first.C, second.C;
  s.D = second.D * first.D;
  return s;
}

StatusOr<StateSpace> Parallel(const StateSpace& a, const StateSpace& b) {
  if (a.inputs() != b.inputs()) return SizeError("b.inputs", b.inputs(), a.inputs());
  if (a.outputs() != b.outputs()) return SizeError("b.outputs", b.outputs(), a.outputs());
  StatusOr<double> ts = JointSampleTime(a, b);
  if (!ts.ok()) return ts.status();
  StateSpace s;
  s.sample_time_s = *ts;
  s.A = BlockDiagonal(a.A, b.A);
  s.B.resize(a.states() + b.states(), a.inputs());
  s.B << a.B, b.B;
  s.C.resize(a.outputs(), a.states() + b.states());
  s.C << a.C, b.C;
  s.D = a.D + b.D;
  return s;
}

StatusOr<StateSpace> Feedback(const StateSpace& forward, const StateSpace& feedback, int sign) {
  if (feedback.inputs() != forward.outputs())
    return SizeError("feedback.inputs", feedback.inputs(), forward.outputs());
  if (feedback.outputs() != forward.inputs())
    return SizeError("feedback.outputs", feedback.outputs(), forward.inputs());
  if (sign != 1 && sign != -1) return InvalidArgument("sign", "must be +1 or -1");
  StatusOr<double> ts = JointSampleTime(forward, feedback);
  if (!ts.ok()) return ts.status();
  const int n1 = forward.states(), n2 = feedback.states();
  const int p = forward.outputs(), m = forward.inputs();
  const double sg = sign;
  // e = u + sg (C2 x2 + D2 y), y = C1 x1 + D1 e  =>  (I - sg D1 D2) y = C1 x1 + sg D1 C2 x2 + D1 u.
  const Eigen::MatrixXd loop = Eigen::MatrixXd::Identity(p, p) - sg * forward.D * feedback.D;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(loop);
  if (!lu.isInvertible())
    return InvalidArgument("feedback.D", "I - sign D_forward D_feedback is singular");
  Eigen::MatrixXd cy_states(p, n1 + n2);
  cy_states << forward.C, sg * forward.D * feedback.C;
  const Eigen::MatrixXd cy = lu.solve(cy_states), dy = lu.solve(forward.D);
  Eigen::MatrixXd ce = Eigen::MatrixXd::Zero(m, n1 + n2);
  ce.rightCols(n2) = sg * feedback.C;
  ce += sg * feedback.D * cy;
  const Eigen::MatrixXd de = Eigen::MatrixXd::Identity(m, m) + sg * feedback.D * dy;
  StateSpace s;
  s.sample_time_s = *ts;
  s.A = BlockDiagonal(forward.A, feedback.A);
  s.A.topRows(n1) += forward.B * ce;
  s.A.bottomRows(n2) += feedback.B * cy;
  s.B.resize(n1 + n2, m);
  s.B << forward.B * de, feedback.B * dy;
  s.C = cy;
  s.D = dy;
  return s;
}

StatusOr<StateSpace> Append(const std::vector<StateSpace>& models) {
  StateSpace s = StaticGain(Eigen::MatrixXd(0, 0));
  for (const StateSpace& m : models) {
    StatusOr<double> ts = JointSampleTime(s, m);
    if (!ts.ok()) return ts.status();
    s.A = BlockDiagonal(s.A, m.A);
    s.B = BlockDiagonal(s.B, m.B);
    s.C = BlockDiagonal(s.C, m.C);
    s.D = BlockDiagonal(s.D, m.D);
    s.sample_time_s = *ts;
  }
  return s;
}

BalancedRealisation BalanceStates(const StateSpace& model) {
  const int n = model.states();
  BalancedRealisation out{model, Eigen::VectorXd::Ones(n)};
  StateSpace& s = out.model;
  // dgebal's rule: scale state i by 2^k when that brings its column and row norms closer and cuts
  // their sum by at least 5 %; sweep until a sweep changes nothing.
  constexpr double kRadix = 2.0;
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const double col = s.A.col(i).lpNorm<1>() - std::abs(s.A(i, i)) + s.C.col(i).lpNorm<1>();
      const double row = s.A.row(i).lpNorm<1>() - std::abs(s.A(i, i)) + s.B.row(i).lpNorm<1>();
      if (col == 0.0 || row == 0.0) continue;
      double f = 1.0, c = col, r = row;
      while (c < r / kRadix) {
        c *= kRadix;
        r /= kRadix;
        f *= kRadix;
      }
      while (c >= r * kRadix) {
        c /= kRadix;
        r *= kRadix;
        f /= kRadix;
      }
      if (c + r >= 0.95 * (col + row)) continue;
      // x_i = f x~_i: column i of A and C times f, row i of A and B divided by f.
      s.A.col(i) *= f;
      s.C.col(i) *= f;
      s.A.row(i) /= f;
      s.B.row(i) /= f;
      out.scaling[i] *= f;
      changed = true;
    }
    if (!changed) break;
  }
  return out;
}

}  // namespace servotune::lti
