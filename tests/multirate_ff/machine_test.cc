// servotune-sim's multirate-ff run (clients/sim/multirate_ff_trials.*): the simulated machine of
// the Table 2.1 request (its true model, the ILC machine's exact modal simulation on T_s / 8) gives
// the plugin's own true-model errors when the plugin evaluates on the same grid, and the feedback
// closes what open loop cannot (case 4's rigid-body drift).
#include <gtest/gtest.h>

#include "multirate_ff.h"
#include "multirate_ff_trials.h"
#include "reference_script.h"

namespace servotune::multirate_ff {
namespace {

using testing::Example;

sim::PluginCall InProcess() {
  return [](const std::string& payload) -> StatusOr<std::string> {
    v1::MultirateFfRequest request;
    if (!request.ParseFromString(payload)) return InvalidArgument("payload", "not a request");
    v1::MultirateFfResult result;
    if (Status s = Design(request, &result); !s.ok()) return s;
    return result.SerializeAsString();
  };
}

TEST(Machine, OpenLoopIsThePluginsTrueModelEvaluation) {
  v1::MultirateFfRequest request = Example("multirate_ff_table21.json");
  request.set_fine_steps(8);  // the machine's grid, T_s / 8
  request.set_skip_gain(true);
  auto run = sim::RunMultirateFf(request, InProcess(), nullptr);
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_EQ(run->machine(), "true model");
  ASSERT_TRUE(run->feedback());
  v1::MultirateFfResult result;
  ASSERT_TRUE(Design(request, &result).ok());
  ASSERT_EQ(run->designs_size(), result.designs_size());
  for (int d = 0; d < run->designs_size(); ++d) {
    const double plugin = result.designs(d).true_model().error_rms(0);
    EXPECT_NEAR(run->designs(d).rms_continuous(0), plugin, 1e-11 * plugin) << d;
    EXPECT_NEAR(run->designs(d).rms_on_sample(0),
                result.designs(d).true_model().error_rms_on_sample(0), 1e-11 * plugin)
        << d;
    std::printf("%-8s w/o FB %.4g m, with FB %.4g m\n", run->designs(d).name().c_str(),
                run->designs(d).rms_continuous(0), run->designs(d).rms_continuous_feedback(0));
  }
  // Feedback (PD, 5 Hz, 6 dB modulus margin) takes case 4's drift down by 10x; the others stay
  // within 40 % of their open-loop error.
  EXPECT_LT(run->designs(3).rms_continuous_feedback(0), 0.1 * run->designs(3).rms_continuous(0));
  for (int d : {0, 1, 2, 4, 5}) {
    EXPECT_LT(run->designs(d).rms_continuous_feedback(0), 1.4 * run->designs(d).rms_continuous(0));
    EXPECT_GT(run->designs(d).rms_continuous_feedback(0), 0.6 * run->designs(d).rms_continuous(0));
  }
  EXPECT_EQ(run->best_open_loop(), 4u);
}

TEST(Machine, NeedsAModalModel) {
  v1::MultirateFfRequest request = Example("multirate_ff_two_inertia.json");
  auto plant = sim::MachinePlant(request, false);
  ASSERT_FALSE(plant.ok());
  EXPECT_EQ(plant.status().field(), "model.modes");
}

}  // namespace
}  // namespace servotune::multirate_ff
