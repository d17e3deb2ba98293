#include "evaluation.h"

#include <cmath>
#include <complex>
#include <numbers>

#include "servotune/sdk/lti/simulate.h"
#include "servotune/sdk/lti/stable_inversion.h"

namespace servotune::multirate_ff {
namespace {

using Complex = std::complex<double>;

double Rms(const Eigen::RowVectorXd& v) {
  return v.size() ? std::sqrt(v.squaredNorm() / static_cast<double>(v.size())) : 0.0;
}

}  // namespace

StatusOr<GeneratedFeedforward> GenerateFeedforward(const FeedforwardLaw& law,
                                                   const lti::DesiredState& desired, int samples,
                                                   double delta) {
  const int frame = law.frame_samples, m = static_cast<int>(law.next.rows()) / frame;
  const int frames = (samples + frame - 1) / frame;
  // Two frames past the trial: the reference is at rest there, so w is constant at the end and
  // the filter's backward part starts from its true steady state.
  const int extended = frames + 2;
  std::vector<double> times(extended + 1);
  for (int i = 0; i <= extended; ++i) times[i] = i * frame * delta;
  const Eigen::MatrixXd x = desired.At(times);
  Eigen::MatrixXd w(m, static_cast<Eigen::Index>(extended) * frame);
  for (int i = 0; i < extended; ++i) {
    const Eigen::VectorXd block = law.next * x.col(i + 1) + law.now * x.col(i);
    for (int p = 0; p < frame; ++p) w.col(i * frame + p) = block.segment(p * m, m);
  }
  GeneratedFeedforward out;
  if (law.filter) {
    auto bounded = lti::SolveBounded(*law.filter, w);  // (2.13)-(2.17)
    if (!bounded.ok()) return bounded.status();
    out.u = bounded->output.leftCols(samples);
  } else {
    out.u = w.leftCols(samples);
  }
  out.frames = x.leftCols(frames + 1);
  return out;
}

StatusOr<Evaluation> Evaluate(const lti::StateSpace& plant, const Eigen::MatrixXd& u,
                              const Reference& reference, double delta, int fine_steps,
                              const FeedforwardLaw* law, const Eigen::MatrixXd* frames) {
  auto response =
      lti::SimulateHeld(plant, Eigen::VectorXd::Zero(plant.states()), u, delta, fine_steps);
  if (!response.ok()) return response.status();
  const Eigen::Index points = response->output.cols(), outputs = plant.outputs();
  Evaluation out;
  out.error.resize(outputs, points);
  const double h = delta / fine_steps;
  for (Eigen::Index o = 0; o < outputs; ++o) {
    for (Eigen::Index j = 0; j < points; ++j)
      out.error(o, j) = reference.outputs[o].Value(j * h, 0) - response->output(o, j);
    out.rms.push_back(Rms(out.error.row(o)));
    out.max.push_back(out.error.row(o).cwiseAbs().maxCoeff());
    Eigen::RowVectorXd on_sample(u.cols());
    for (Eigen::Index k = 0; k < u.cols(); ++k) on_sample[k] = out.error(o, k * fine_steps);
    out.rms_on_sample.push_back(Rms(on_sample));
  }
  if (law != nullptr && frames != nullptr) {
    double worst = 0.0, scale = 0.0;
    for (Eigen::Index i = 0; i < frames->cols(); ++i) {
      const Eigen::Index k = i * law->frame_samples;
      if (k > u.cols()) break;
      const Eigen::VectorXd target = law->tracked * frames->col(i);
      worst =
          std::max(worst, (law->tracked * response->state.col(k) - target).cwiseAbs().maxCoeff());
      scale = std::max(scale, target.cwiseAbs().maxCoeff());
    }
    out.state_tracking_error = scale > 0.0 ? worst / scale : worst;
  }
  return out;
}

Eigen::MatrixXd PerformanceGain(const FeedforwardLaw& law, const lti::DesiredState& desired,
                                const lti::StateSpace& plant, double delta, int fine_steps,
                                const std::vector<double>& freq_hz) {
  const int frame = law.frame_samples, m = static_cast<int>(law.next.rows()) / frame;
  const int outputs = plant.outputs(), n = plant.states();
  Eigen::MatrixXd gain(outputs, static_cast<Eigen::Index>(freq_hz.size()));
  auto sample = lti::ZohDiscretize(plant, delta);
  auto fine = lti::ZohDiscretize(plant, delta / fine_steps);
  if (!sample.ok() || !fine.ok()) {
    gain.setConstant(std::numeric_limits<double>::quiet_NaN());
    return gain;
  }
  // A_d^(N - 1 - p) B_d, the frame's input-to-state maps, and A_d^N.
  std::vector<Eigen::MatrixXcd> input_to_frame(frame);
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(n, n);
  for (int p = frame - 1; p >= 0; --p) {
    input_to_frame[p] = (power * sample->B).cast<Complex>();
    power = power * sample->A;
  }
  const Eigen::MatrixXcd a_frame = power.cast<Complex>();
  const Eigen::MatrixXcd a_fine = fine->A.cast<Complex>(), b_fine = fine->B.cast<Complex>();
  const Eigen::MatrixXcd c = plant.C.cast<Complex>();
  const Complex j(0.0, 1.0);
  for (size_t f = 0; f < freq_hz.size(); ++f) {
    const double w = 2.0 * std::numbers::pi * freq_hz[f];
    for (int o = 0; o < outputs; ++o) {
      Eigen::VectorXcd r = Eigen::VectorXcd::Zero(outputs);
      r[o] = 1.0;
      // The desired state and the frame FIR in steady state: w[i N + p] = h[p] e^(j w (i N + p)
      // delta).
      const Eigen::VectorXcd x = desired.Phasor(r, w);
      const Eigen::VectorXcd g =
          (law.next.cast<Complex>() * std::exp(j * w * (frame * delta)) + law.now.cast<Complex>()) *
          x;
      std::vector<Eigen::VectorXcd> h(frame);
      for (int p = 0; p < frame; ++p) h[p] = g.segment(p * m, m) * std::exp(-j * w * (p * delta));
      if (law.filter) {
        // W on each of the N harmonics e^(j (w delta + 2 pi q / N) k) of the frame-periodic h.
        const lti::StateSpace& filter = *law.filter;
        std::vector<Eigen::VectorXcd> filtered(frame, Eigen::VectorXcd::Zero(m));
        for (int q = 0; q < frame; ++q) {
          Eigen::VectorXcd harmonic = Eigen::VectorXcd::Zero(m);
          for (int p = 0; p < frame; ++p)
            harmonic += h[p] * std::exp(-j * (2.0 * std::numbers::pi * q * p / frame));
          harmonic /= static_cast<double>(frame);
          const Complex z = std::exp(j * (w * delta + 2.0 * std::numbers::pi * q / frame));
          Eigen::MatrixXcd resolvent = -filter.A.cast<Complex>();
          resolvent.diagonal().array() += z;
          const Eigen::VectorXcd response =
              filter.C.cast<Complex>() *
                  resolvent.partialPivLu().solve(filter.B.cast<Complex>() * harmonic) +
              filter.D.cast<Complex>() * harmonic;
          for (int p = 0; p < frame; ++p)
            filtered[p] += response * std::exp(j * (2.0 * std::numbers::pi * q * p / frame));
        }
        h = filtered;
      }
      // The plant's periodic steady state: x(T_f) = e^(j w T_f) x(0).
      Eigen::VectorXcd forced = Eigen::VectorXcd::Zero(n);
      std::vector<Eigen::VectorXcd> u(frame);
      for (int p = 0; p < frame; ++p) {
        u[p] = h[p] * std::exp(j * w * (p * delta));
        forced += input_to_frame[p] * u[p];
      }
      Eigen::MatrixXcd lhs = -a_frame;
      lhs.diagonal().array() += std::exp(j * w * (frame * delta));
      Eigen::FullPivLU<Eigen::MatrixXcd> lu(lhs);
      if (!lu.isInvertible()) {
        gain(o, static_cast<Eigen::Index>(f)) = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      Eigen::VectorXcd state = lu.solve(forced);
      double sum = 0.0;
      for (int p = 0; p < frame; ++p) {
        const Eigen::VectorXcd bu = b_fine * u[p];
        for (int l = 0; l < fine_steps; ++l) {
          const double t = (p * fine_steps + l) * (delta / fine_steps);
          sum += (r * std::exp(j * w * t) - c * state).squaredNorm();
          state = a_fine * state + bu;
        }
      }
      gain(o, static_cast<Eigen::Index>(f)) = std::sqrt(sum / (frame * fine_steps));
    }
  }
  return gain;
}

}  // namespace servotune::multirate_ff
