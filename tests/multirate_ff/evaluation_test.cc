// The continuous-time judgement of a feedforward on a case with a closed form: the integrator
// G = 1/s, whose multirate inverse (N = 1) makes y(t) the linear interpolation of r's samples.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "multirate_ff.h"

namespace servotune::multirate_ff {
namespace {

using Complex = std::complex<double>;

v1::MultirateFfRequest Integrator() {
  v1::MultirateFfRequest request;
  request.set_sample_time_s(0.01);
  request.mutable_model()->mutable_transfer_function()->add_num(1.0);
  request.mutable_model()->mutable_transfer_function()->add_den(1.0);
  request.mutable_model()->mutable_transfer_function()->add_den(0.0);
  request.mutable_reference()->set_trial_length_s(0.3);
  v1::IlcSimMove* move = request.mutable_reference()->add_moves();
  move->set_start_s(0.023);
  move->set_duration_s(0.1);
  move->set_distance(2.0);
  request.add_approaches()->set_kind("multirate");
  request.add_approaches()->set_kind("single_rate");
  request.set_fine_steps(10);
  request.add_gain_freq_hz(3.0);
  request.add_gain_freq_hz(17.0);
  request.add_gain_freq_hz(41.0);
  return request;
}

double Move(double t) {
  const double tau = std::clamp((t - 0.023) / 0.1, 0.0, 1.0);
  return 2.0 * std::pow(tau, 4) * (35 - 84 * tau + 70 * tau * tau - 20 * tau * tau * tau);
}

TEST(Evaluation, IntegratorFollowsTheLinearInterpolationOfTheSamples) {
  v1::MultirateFfResult result;
  const Status s = Design(Integrator(), &result);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(result.samples(), 30u);
  for (int d = 0; d < 2; ++d) {
    const v1::MultirateFfEvaluation& e = result.designs(d).design_model();
    ASSERT_EQ(e.error().cols(), 300u);
    double sum = 0.0;
    for (int j = 0; j < 300; ++j) {
      const int k = j / 10;
      const double s_frac = (j % 10) / 10.0, t = j * 0.001;
      const double y = (1 - s_frac) * Move(k * 0.01) + s_frac * Move((k + 1) * 0.01);
      EXPECT_NEAR(e.error().data(j), Move(t) - y, 1e-13) << d << " " << j;
      sum += std::pow(Move(t) - y, 2);
    }
    EXPECT_NEAR(e.error_rms(0), std::sqrt(sum / 300), 1e-13);
    // |E_r| of the interpolation: e_c(tau) = e^(j w tau) - (1 - s) - s e^(j w delta).
    for (int f = 0; f < 3; ++f) {
      const double w = 2 * std::numbers::pi * result.gain_freq_hz(f);
      double ms = 0.0;
      for (int l = 0; l < 10; ++l) {
        const double frac = l / 10.0;
        ms += std::norm(std::exp(Complex(0, w * frac * 0.01)) - (1 - frac) -
                        frac * std::exp(Complex(0, w * 0.01)));
      }
      EXPECT_NEAR(e.gain().data(f), std::sqrt(ms / 10), 1e-12) << d << " " << f;
    }
  }
}

}  // namespace
}  // namespace servotune::multirate_ff
