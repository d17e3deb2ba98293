// M 3.5: the two-inertia motor bench (Table 3.2, (3.39)-(3.40)) at T_u = 0.4 ms (3.5.2). The
// procedure of M 3.4.3 picks (sigma_1, sigma_2) = (2, 2), the largest sigma_c1(B); the chosen set
// gives the smallest continuous RMS error of all admissible sets, simulated here and by scipy
// (multirate_ff_reference.py bench, its own B and simulation); the multirate input tracks the state
// exactly every frame; and it beats the MIMO single-rate inversion (M 3.5.3).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "multirate_ff.h"
#include "reference_script.h"

namespace servotune::multirate_ff {
namespace {

using testing::Example;

TEST(TwoInertiaBench, ChoosesTwoTwoAndItHasTheSmallestError) {
  v1::MultirateFfResult result;
  const Status s = Design(Example("multirate_ff_two_inertia.json"), &result);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(result.multiplicity_sets_size(), 5);
  auto lines = testing::RunReference("bench");
  ASSERT_TRUE(lines.has_value()) << "multirate_ff_reference.py bench failed";
  ASSERT_EQ(lines->size(), 5u);
  double chosen_rms = 0.0, best_other = 1e300;
  for (int i = 0; i < 5; ++i) {
    const v1::MultirateFfMultiplicitySet& set = result.multiplicity_sets(i);
    const std::vector<std::string>& ref = (*lines)[i];
    ASSERT_EQ(set.multiplicities(0), std::stoul(ref[1]));
    ASSERT_TRUE(set.admissible()) << set.reason();
    // sigma_c1 of (3.35) and the RMS of both outputs against scipy's own design and simulation.
    EXPECT_NEAR(set.sigma_c1(), std::stod(ref[3]), 1e-7 * std::stod(ref[3])) << i;
    ASSERT_EQ(set.error_rms_size(), 2);
    for (int o = 0; o < 2; ++o)
      EXPECT_NEAR(set.error_rms(o), std::stod(ref[4 + o]), 1e-6 * std::stod(ref[4 + o])) << i;
    const double total = std::hypot(set.error_rms(0), set.error_rms(1));
    std::printf("(%u, %u)  sigma_c1 %.4g  RMS e %.4g %.4g rad%s\n", set.multiplicities(0),
                set.multiplicities(1), set.sigma_c1(), set.error_rms(0), set.error_rms(1),
                set.chosen() ? "  <- chosen" : "");
    if (set.chosen()) {
      EXPECT_EQ(set.multiplicities(0), 2u);
      EXPECT_EQ(set.multiplicities(1), 2u);
      chosen_rms = total;
    } else {
      best_other = std::min(best_other, total);
    }
  }
  EXPECT_GT(chosen_rms, 0.0);
  EXPECT_LT(chosen_rms, best_other);
  const v1::MultirateFfDesign& multirate = result.designs(0);
  EXPECT_EQ(multirate.lifting_samples(), 2u);
  EXPECT_EQ(multirate.multiplicities(0), 2u);
  EXPECT_EQ(multirate.multiplicities(1), 2u);
  // M 3.5.3: the multirate controller beats the single-rate one (one pole near z = -1).
  const v1::MultirateFfDesign& single = result.designs(1);
  EXPECT_LT(
      std::hypot(multirate.design_model().error_rms(0), multirate.design_model().error_rms(1)),
      std::hypot(single.design_model().error_rms(0), single.design_model().error_rms(1)));
  double nearest_minus_one = 1e300;
  for (int p = 0; p < single.controller_poles_re_size(); ++p)
    nearest_minus_one = std::min(nearest_minus_one, std::hypot(single.controller_poles_re(p) + 1.0,
                                                               single.controller_poles_im(p)));
  EXPECT_LT(nearest_minus_one, 1e-2);
  EXPECT_EQ(result.best(), 0u);
  // sigma_c1 is one of the headline metrics.
  bool sigma_metric = false;
  for (const v1::Metric& m : result.outcome().metrics())
    sigma_metric |= m.name() == "sigma_c1" && m.after() == multirate.sigma_c1();
  EXPECT_TRUE(sigma_metric);
}

// Exact state tracking every frame T_f = 2 T_u, checked by scipy on the plugin's input.
TEST(TwoInertiaBench, MultirateInputTracksTheStateEveryFrame) {
  v1::MultirateFfResult result;
  ASSERT_TRUE(Design(Example("multirate_ff_two_inertia.json"), &result).ok());
  const v1::MultirateFfDesign& d = result.designs(0);
  EXPECT_LT(d.design_model().state_tracking_error(), 1e-11);
  const std::string path = testing::WriteRows(testing::Matrix(d.feedforward()));
  auto lines = testing::RunReference("trackbench " + path + " 2 2");
  std::remove(path.c_str());
  ASSERT_TRUE(lines.has_value());
  ASSERT_EQ((*lines)[0][0], "state_error");
  EXPECT_LT(std::stod((*lines)[0][1]), 1e-11);
}

}  // namespace
}  // namespace servotune::multirate_ff
