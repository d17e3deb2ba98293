#include "weights.h"

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/interconnect.h"

namespace servotune::loop_shaping {
namespace {

using Complex = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// w_ro(s) = w^2 / (s^2 + 1.4 w s + w^2).
Complex Rolloff(double w, Complex s) { return w * w / (s * s + 1.4 * w * s + w * w); }

// W_2 = w_ro(s) I: per channel the states [y, y' / w].
lti::StateSpace RolloffWeight(int n, double w) {
  lti::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  s.B = Eigen::MatrixXd::Zero(2 * n, n);
  s.C = Eigen::MatrixXd::Zero(n, 2 * n);
  s.D = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    s.A(2 * i, 2 * i + 1) = w;
    s.A(2 * i + 1, 2 * i) = -w;
    s.A(2 * i + 1, 2 * i + 1) = -1.4 * w;
    s.B(2 * i + 1, i) = w;
    s.C(i, 2 * i) = 1.0;
  }
  return s;
}

}  // namespace

StatusOr<Weights> ClassicalWeights(const ModalPlant& plant, const Directionality& directions,
                                   const WeightOptions& options) {
  const int n = plant.n;
  const double w1 = kTwoPi * options.crossover_low_hz, wc = kTwoPi * options.crossover_hz;
  const double wro = kTwoPi * options.rolloff_hz;
  // Step 6: the decoupled plant's diagonal at f_c, from the whole model.
  StatusOr<frf::Frf> p_c = lti::FrequencyResponse(
      plant.Realisation(), Eigen::ArrayXd::Constant(1, options.crossover_hz));
  if (!p_c.ok()) return p_c.status();
  const Eigen::MatrixXcd decoupled = directions.t_y1 * p_c->at(0) * directions.t_u1;
  const Complex s_c(0.0, wc);
  const Complex shape = (1.0 + w1 / s_c) * Rolloff(wro, s_c);
  Weights w;
  w.loop_gains.resize(n);
  for (int i = 0; i < n; ++i) {
    const double gain = std::abs(decoupled(i, i) * shape);
    if (!(gain > 0.0) || !std::isfinite(gain))
      return Status(StatusCode::kFailed,
                    "the decoupled loop " + std::to_string(i) + " has no gain at the crossover");
    w.loop_gains[i] = 1.0 / gain;
  }
  // W_11 = T_u1 (diag(k w_1) / s + diag(k)) T_y1: n integrators.
  w.w1.A = Eigen::MatrixXd::Zero(n, n);
  w.w1.B = directions.t_y1;
  w.w1.C = directions.t_u1 * (w.loop_gains * w1).asDiagonal();
  w.w1.D = directions.t_u1 * w.loop_gains.asDiagonal() * directions.t_y1;
  w.w2 = RolloffWeight(n, wro);
  return w;
}

StatusOr<Weights> MultivariableWeights(const Weights& classical, const Directionality& directions,
                                       const WeightOptions& options) {
  const double w1 = kTwoPi * options.crossover_low_hz, w2 = kTwoPi * options.crossover_high_hz;
  const double w3 = kTwoPi * options.damping_band_high_hz;
  const Eigen::VectorXd v = directions.target_input_direction();   // T_u2 e_j
  const Eigen::VectorXd u = directions.target_output_direction();  // (e_j^T T_y2)^T
  // ||W_11(j w_2)^-1 v|| with W_11^-1 = T_y1^-1 diag(1 / (k_i (1 + w_1 / s))) T_u1^-1 (orthogonal).
  const Complex s2(0.0, w2);
  const Eigen::VectorXcd inner =
      (classical.loop_gains.cast<Complex>() * (1.0 + w1 / s2)).cwiseInverse().asDiagonal() *
      (directions.t_u1.transpose() * v).cast<Complex>();
  const Complex h2 = (s2 / w2) / (1.0 + s2 / w3);
  Weights w = classical;
  w.derivative_k12 = options.derivative_gain / (std::abs(h2) * inner.norm());
  // T_u2 W_12 T_y2 = k12 h(s) v u^T with h(s) = (w_3 / w_2) (1 - w_3 / (s + w_3)): one state.
  const double g = w.derivative_k12 * w3 / w2;
  lti::StateSpace derivative;
  derivative.A = Eigen::MatrixXd::Constant(1, 1, -w3);
  derivative.B = u.transpose();
  derivative.C = -g * w3 * v;
  derivative.D = g * v * u.transpose();
  StatusOr<lti::StateSpace> sum = lti::Parallel(classical.w1, derivative);
  if (!sum.ok()) return sum.status();
  w.w1 = *sum;
  return w;
}

}  // namespace servotune::loop_shaping
