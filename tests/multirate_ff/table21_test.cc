// M Table 2.1 on the thesis's model (2.100)-(2.101), delta = 10 ms, e(t) on delta / 20: the
// ordering of the "G_c w/o FB" and "G-hat w/o FB" columns, the equalities 5 = 7 and 6 = 8, case 4
// diverging, every RMS against the independent scipy reference (multirate_ff_reference.py), the
// exact state tracking of the multirate inversion against a scipy simulation of its input, and the
// frequency-domain statements of M 2.5.2 about |E_r| (2.102).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "multirate_ff.h"
#include "reference_script.h"

namespace servotune::multirate_ff {
namespace {

using testing::Example;

// The thesis's Table 2.1 [nm], for the printout beside ours (its reference is not given).
constexpr double kThesisGc[9] = {0, 9862, 5174, 8199, 0, 9309, 8559, 9309, 8559};
constexpr double kThesisGhat[9] = {0, 16811, 11646, 12176, 0, 11280, 14547, 11280, 14547};

class Table21 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    result_ = new v1::MultirateFfResult;
    status_ = new Status(Design(Example("multirate_ff_table21.json"), result_));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete status_;
  }
  // Case c (1..8) is design c - 1.
  static double Gc(int c) { return result_->designs(c - 1).design_model().error_rms(0); }
  static double Ghat(int c) { return result_->designs(c - 1).true_model().error_rms(0); }

  static v1::MultirateFfResult* result_;
  static Status* status_;
};

v1::MultirateFfResult* Table21::result_ = nullptr;
Status* Table21::status_ = nullptr;

TEST_F(Table21, OrderingOfBothColumnsAsTheThesis) {
  ASSERT_TRUE(status_->ok()) << status_->ToString();
  ASSERT_EQ(result_->designs_size(), 8);
  std::printf("case   G_c w/o FB [nm] (thesis)   G-hat w/o FB [nm] (thesis)\n");
  for (int c = 1; c <= 8; ++c) {
    if (c == 4) {
      std::printf("%4d   %12.0f (>1 mm)      %12.0f (>1 mm)\n", c, Gc(c) * 1e9, Ghat(c) * 1e9);
      continue;
    }
    std::printf("%4d   %12.0f (%6.0f)      %12.0f (%6.0f)\n", c, Gc(c) * 1e9, kThesisGc[c],
                Ghat(c) * 1e9, kThesisGhat[c]);
  }
  // G_c w/o FB: case 2 best, then 3, then 6 = 8, then 5 = 7, then 1; case 4 diverges.
  EXPECT_LT(Gc(2), Gc(3));
  EXPECT_LT(Gc(3), Gc(6));
  EXPECT_LT(Gc(6), Gc(5));
  EXPECT_LT(Gc(5), Gc(1));
  EXPECT_GT(Gc(4), 1e-3);
  // G-hat w/o FB: 5 = 7 best, then 2, then 3, then 6 = 8, then 1; case 4 diverges.
  EXPECT_LT(Ghat(5), Ghat(2));
  EXPECT_LT(Ghat(2), Ghat(3));
  EXPECT_LT(Ghat(3), Ghat(6));
  EXPECT_LT(Ghat(6), Ghat(1));
  EXPECT_GT(Ghat(4), 1e-3);
  // The best through the true model is case 5 (= 7, the earlier one wins the tie).
  EXPECT_EQ(result_->best(), 4u);
  EXPECT_EQ(result_->best_by(), "true model");
}

// M 2.5.2: "the discretization only affects the dynamics of zeros, and the choice of the pole does
// not affect the performance": the input itself is the same to round-off.
TEST_F(Table21, PoleAssignmentDoesNotChangeTheInput) {
  ASSERT_TRUE(status_->ok());
  for (const auto& [a, b] : {std::pair{5, 7}, std::pair{6, 8}}) {
    const Eigen::MatrixXd ua = testing::Matrix(result_->designs(a - 1).feedforward());
    const Eigen::MatrixXd ub = testing::Matrix(result_->designs(b - 1).feedforward());
    EXPECT_LT((ua - ub).cwiseAbs().maxCoeff(), 1e-10 * ua.cwiseAbs().maxCoeff()) << a << " " << b;
    EXPECT_NEAR(Gc(a), Gc(b), 1e-9 * Gc(a));
    EXPECT_NEAR(Ghat(a), Ghat(b), 1e-9 * Ghat(a));
  }
  // (2.98): D*_mr = 0 when G_mr keeps the shift zero (cases 5, 7), not otherwise (6, 8).
  EXPECT_LT(result_->designs(4).d_star_mr(), 1e-10);
  EXPECT_LT(result_->designs(6).d_star_mr(), 1e-10);
  EXPECT_GT(result_->designs(5).d_star_mr(), 0.5);
  EXPECT_GT(result_->designs(7).d_star_mr(), 0.5);
  EXPECT_EQ(result_->designs(5).warnings_size(), 1);
}

TEST_F(Table21, AgreesWithTheScipyReference) {
  ASSERT_TRUE(status_->ok());
  auto lines = testing::RunReference("table21");
  ASSERT_TRUE(lines.has_value()) << "multirate_ff_reference.py table21 failed";
  int cases = 0;
  for (const auto& w : *lines) {
    if (w[0] == "case") {
      const int c = std::stoi(w[1]);
      const v1::MultirateFfDesign& d = result_->designs(c - 1);
      // The ccf route and the Sylvester route against the normal form and [V, V_x]: agreement to
      // the conditioning of each design (case 4's rigid body drifts, 1e-9).
      EXPECT_NEAR(d.design_model().error_rms(0), std::stod(w[2]), 1e-9 * std::stod(w[2])) << c;
      EXPECT_NEAR(d.true_model().error_rms(0), std::stod(w[3]), 1e-9 * std::stod(w[3])) << c;
      EXPECT_NEAR(d.design_model().error_max(0), std::stod(w[4]), 1e-9 * std::stod(w[4])) << c;
      EXPECT_NEAR(d.true_model().error_max(0), std::stod(w[5]), 1e-9 * std::stod(w[5])) << c;
      ++cases;
    } else if (w[0] == "dstar") {
      const int c = std::stoi(w[1]);
      EXPECT_NEAR(result_->designs(c - 1).d_star_mr(), std::stod(w[2]), 1e-9) << c;
    } else if (w[0] == "sylvester") {
      EXPECT_LT(std::stod(w[2]), 1e-9) << "(2.92) residual of case " << w[1];
    }
  }
  EXPECT_EQ(cases, 8);
}

// Multirate inversion (case 2) tracks the full state exactly every N = 4 samples: the plugin's u
// simulated by scipy (expm ZOH at delta / 20), against x^ of the ccf formula (2.29)-(2.41).
TEST_F(Table21, MultirateInversionTracksTheStateEveryFrame) {
  ASSERT_TRUE(status_->ok());
  const v1::MultirateFfDesign& d = result_->designs(1);
  ASSERT_EQ(d.lifting_samples(), 4u);
  EXPECT_LT(d.design_model().state_tracking_error(), 1e-11);
  const std::string path = testing::WriteRows(testing::Matrix(d.feedforward()).transpose());
  auto lines = testing::RunReference("track21 " + path);
  std::remove(path.c_str());
  ASSERT_TRUE(lines.has_value());
  ASSERT_EQ((*lines)[0][0], "state_error");
  const double error = std::stod((*lines)[0][1]);
  std::printf("case 2: max_i |x(4 i delta) - x^| / max |x^| = %.3g (scipy)\n", error);
  EXPECT_LT(error, 1e-10);  // scipy's ccf route (2.39) costs a digit
  // The single-rate inversion tracks the output at every sample (2.11), not the state.
  EXPECT_LT(result_->designs(0).design_model().state_tracking_error(), 1e-11);
  EXPECT_LT(result_->designs(0).design_model().error_rms_on_sample(0), 1e-10 * Gc(1));
}

// M 2.5.2 on |E_r| (2.102): at low frequency case 1 < 5 = 7 < 2 < 3 on G_c; case 4 large at every
// frequency; on G-hat all but case 4 alike at low frequency (the unmodelled compliance).
TEST_F(Table21, PerformanceGainAsFigures26And27) {
  ASSERT_TRUE(status_->ok());
  ASSERT_GT(result_->gain_freq_hz_size(), 10);
  ASSERT_LT(result_->gain_freq_hz(0), 2.0);
  auto gain = [&](int c, bool truth, int f) {
    const v1::MultirateFfDesign& d = result_->designs(c - 1);
    return testing::Matrix(truth ? d.true_model().gain() : d.design_model().gain())(0, f);
  };
  EXPECT_LT(gain(1, false, 0), gain(5, false, 0));
  EXPECT_NEAR(gain(5, false, 0), gain(7, false, 0), 1e-9 * gain(5, false, 0));
  EXPECT_LT(gain(5, false, 0), gain(2, false, 0));
  EXPECT_LT(gain(2, false, 0), gain(3, false, 0));
  for (int f = 0; f < result_->gain_freq_hz_size() / 2; ++f) {
    for (int c : {1, 2, 3, 5, 6}) EXPECT_GT(gain(4, false, f), 3 * gain(c, false, f)) << f;
  }
  for (int c : {1, 2, 3, 5, 6, 7, 8})
    EXPECT_NEAR(gain(c, true, 0), gain(2, true, 0), 0.05 * gain(2, true, 0)) << c;
  EXPECT_GT(gain(4, true, 0), 3 * gain(2, true, 0));
}

}  // namespace
}  // namespace servotune::multirate_ff

namespace servotune::multirate_ff {
namespace {

double CaseRms(const v1::MultirateFfResult& r, int design, bool truth) {
  return truth ? r.designs(design).true_model().error_rms(0)
               : r.designs(design).design_model().error_rms(0);
}

// Without approaches the plugin runs the Table 2.1 family itself: the same eight designs.
TEST(Table21Family, DefaultApproachesAreTheEightCases) {
  v1::MultirateFfRequest explicit_request = testing::Example("multirate_ff_table21.json");
  explicit_request.set_skip_gain(true);
  v1::MultirateFfRequest request = explicit_request;
  request.clear_approaches();
  v1::MultirateFfResult a, b;
  ASSERT_TRUE(Design(explicit_request, &a).ok());
  ASSERT_TRUE(Design(request, &b).ok());
  ASSERT_EQ(b.designs_size(), 8);
  for (int d = 0; d < 8; ++d) {
    EXPECT_EQ(b.designs(d).kind(), a.designs(d).kind()) << d;
    EXPECT_NEAR(CaseRms(b, d, false), CaseRms(a, d, false), 1e-12 * CaseRms(a, d, false)) << d;
    EXPECT_NEAR(CaseRms(b, d, true), CaseRms(a, d, true), 1e-12 * CaseRms(a, d, true)) << d;
  }
}

// The same model as a transfer function (2.101) in controllable canonical form (2.27): the
// single-rate and multirate designs do not depend on the realisation.
TEST(Table21Family, TransferFunctionGivesTheSameDesigns) {
  v1::MultirateFfRequest modal = testing::Example("multirate_ff_table21.json");
  modal.set_skip_gain(true);
  modal.clear_approaches();
  modal.add_approaches()->set_kind("single_rate");
  modal.add_approaches()->set_kind("multirate");
  v1::MultirateFfRequest tf = modal;
  tf.clear_model();
  // 2.44/s^2 + 1.1/(s^2 + 2 zeta w s + w^2) = (3.54 s^2 + 2.44 * 2 zeta w s + 2.44 w^2) /
  // (s^4 + 2 zeta w s^3 + w^2 s^2).
  const double w = 2 * M_PI * 30, zeta = 0.024;
  for (double c : {3.54, 2.44 * 2 * zeta * w, 2.44 * w * w})
    tf.mutable_model()->mutable_transfer_function()->add_num(c);
  for (double c : {1.0, 2 * zeta * w, w * w, 0.0, 0.0})
    tf.mutable_model()->mutable_transfer_function()->add_den(c);
  v1::MultirateFfResult a, b;
  ASSERT_TRUE(Design(modal, &a).ok());
  const Status s = Design(tf, &b);
  ASSERT_TRUE(s.ok()) << s.ToString();
  for (int d = 0; d < 2; ++d) {
    EXPECT_NEAR(CaseRms(b, d, false), CaseRms(a, d, false), 1e-7 * CaseRms(a, d, false)) << d;
    EXPECT_NEAR(CaseRms(b, d, true), CaseRms(a, d, true), 1e-7 * CaseRms(a, d, true)) << d;
  }
}

}  // namespace
}  // namespace servotune::multirate_ff
