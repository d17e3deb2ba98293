// Bad requests are answered with InvalidArgument naming the field (and nothing is computed).
#include <gtest/gtest.h>

#include <algorithm>

#include "multirate_ff.h"
#include "reference_script.h"

namespace servotune::multirate_ff {
namespace {

using testing::Example;

void ExpectInvalid(const v1::MultirateFfRequest& request, const std::string& field,
                   const std::string& words) {
  v1::MultirateFfResult result;
  const Status s = Design(request, &result);
  ASSERT_FALSE(s.ok()) << "expected an error at " << field;
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_EQ(s.field(), field) << s.ToString();
  EXPECT_NE(s.message().find(words), std::string::npos) << s.ToString();
}

v1::MultirateFfRequest Table21() { return Example("multirate_ff_table21.json"); }

// G = 1/s^2 - 2/(s^2 + 2 zeta w s + w^2) has the real zeros zeta w +- w sqrt(1 + zeta^2): one in
// the right half plane. The desired state handles it (M 2.36); the multiplicative inverse (2.97),
// run forward, cannot have its image e^(z delta) > 1 as a pole.
TEST(BadInput, UnstableZeroWhereTheApproachNeedsAStableInverse) {
  v1::MultirateFfRequest request = Table21();
  request.mutable_model()->mutable_modes(0)->set_c(0, 1.0);
  request.mutable_model()->mutable_modes(1)->set_c(0, -2.0);
  request.clear_true_model();
  request.mutable_reference()->mutable_moves(0)->set_start_s(0.2);
  request.mutable_reference()->set_trial_length_s(0.5);
  request.clear_approaches();
  v1::MultirateFfApproach* a = request.add_approaches();
  a->set_kind("multiplicative");
  a->add_modes(0);
  a->set_single_rate_zeros("intrinsic");
  ExpectInvalid(request, "approaches[0].single_rate_zeros", "outside the unit circle");
  // The stable inversion of the single-rate approach and the multirate one do not need it.
  a->set_kind("single_rate");
  a->clear_modes();
  a->clear_single_rate_zeros();
  request.add_approaches()->set_kind("multirate");
  v1::MultirateFfResult result;
  const Status s = Design(request, &result);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(result.continuous_zeros_re_size(), 2);
  EXPECT_GT(std::max(result.continuous_zeros_re(0), result.continuous_zeros_re(1)), 100.0);
  EXPECT_LT(result.designs(1).design_model().state_tracking_error(), 1e-9);
}

TEST(BadInput, MultiplicitiesThatDoNotAddUpToTheOrder) {
  v1::MultirateFfRequest request = Example("multirate_ff_two_inertia.json");
  request.mutable_approaches(0)->add_multiplicities(1);
  request.mutable_approaches(0)->add_multiplicities(2);
  ExpectInvalid(request, "approaches[0].multiplicities",
                "1 + 2 = 3 does not add up to the model order 4");
}

TEST(BadInput, SampleTimeAboveWhatTheModelAllows) {
  v1::MultirateFfRequest request = Table21();
  request.set_sample_time_s(0.02);  // Nyquist 25 Hz, the mode is at 30 Hz
  ExpectInvalid(request, "sample_time_s", "the model allows sample_time_s < 0.0166");
  request.set_sample_time_s(-1.0);
  ExpectInvalid(request, "sample_time_s", "is not positive");
}

TEST(BadInput, ModelsAndApproaches) {
  v1::MultirateFfRequest request = Table21();
  request.mutable_model()->mutable_transfer_function()->add_num(1.0);
  ExpectInvalid(request, "model", "exactly one of");
  request = Table21();
  request.mutable_model()->mutable_modes(1)->clear_b();
  ExpectInvalid(request, "model.modes[1].b", "0 values");
  request = Table21();
  request.mutable_approaches(2)->set_kind("averaged");
  ExpectInvalid(request, "approaches[2].kind", "'averaged' is not");
  request = Table21();
  request.mutable_approaches(2)->set_modes(0, 5);
  ExpectInvalid(request, "approaches[2].modes[0]", "not below the 2 modes");
  request = Table21();
  request.mutable_approaches(4)->set_single_rate_zeros("some");
  ExpectInvalid(request, "approaches[4].single_rate_zeros", "'some' is not");
  request = Table21();
  request.mutable_approaches(4)->add_modes(1);  // nu = n: G_sr has no room for the 2 zeros
  ExpectInvalid(request, "approaches[4].single_rate_zeros", "G_sr needs n - nu = 0");
  // Mode selection needs the modal form.
  request = Example("multirate_ff_two_inertia.json");
  request.mutable_approaches(0)->set_kind("additive");
  request.mutable_approaches(0)->add_modes(0);
  ExpectInvalid(request, "approaches[0].kind", "modal form");
  request = Table21();
  request.mutable_true_model()->mutable_modes(0)->add_b(1.0);
  ExpectInvalid(request, "true_model.modes[1].b", "1 values, mode 0 has 2");
}

TEST(BadInput, References) {
  v1::MultirateFfRequest request = Table21();
  request.mutable_reference()->mutable_moves(0)->set_duration_s(1.0);
  ExpectInvalid(request, "reference.moves[0]", "after trial_length_s");
  request = Table21();
  request.mutable_reference()->mutable_moves(0)->set_output(1);
  ExpectInvalid(request, "reference.moves[0].output", "not below 1");
  // A ramp that starts with a kink: the velocity of r jumps, the relative degree is 2.
  request = Table21();
  v1::MultirateFfSegment* ramp = request.mutable_reference()->add_segments();
  ramp->set_start_s(0.1);
  ramp->set_end_s(0.2);
  ramp->add_coefficients(0.0);
  ramp->add_coefficients(1e-3);
  ExpectInvalid(request, "reference", "derivative 1 jumps");
  request.mutable_reference()->clear_moves();
  request.mutable_reference()->clear_segments();
  ExpectInvalid(request, "reference", "no moves and no segments");
}

}  // namespace
}  // namespace servotune::multirate_ff
