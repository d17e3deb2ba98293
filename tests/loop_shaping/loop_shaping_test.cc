// The loop_shaping plugin (issue 18) on the bundled 3-DOF stage (deploy/examples,
// clients/sim/make_stage_3dof.py): gamma_min and the controllers against Octave's ncfsyn on the
// same plant and weights (one octave-cli run for the whole suite), the Riccati residuals,
// closed-loop stability by eigenvalues and by the Nyquist count, the claims of B Section V (Table
// I, Fig. 10), the CLI, and bad input.
#include "loop_shaping.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "modal_plant.h"
#include "ncf_synthesis.h"
#include "octave_reference.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/lti/interconnect.h"
#include "servotune/sdk/real_matrix.h"

namespace servotune::loop_shaping {
namespace {

const std::string kExample =
    std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/loop_shaping_request.json";

v1::LoopShapingRequest ExampleRequest() {
  v1::LoopShapingRequest r;
  Status s = ReadJsonFile(kExample, &r);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return r;
}

lti::StateSpace FromProto(const v1::LoopShapingStateSpace& p) {
  lti::StateSpace s;
  s.A = *ReadRealMatrix(p.a(), "a");
  s.B = *ReadRealMatrix(p.b(), "b");
  s.C = *ReadRealMatrix(p.c(), "c");
  s.D = *ReadRealMatrix(p.d(), "d");
  s.sample_time_s = p.sample_time_s();
  return s;
}

double MaxRelativeDifference(const frf::Frf& a, const frf::Frf& b) {
  double worst = 0.0;
  for (int k = 0; k < a.points(); ++k)
    worst = std::max(worst, (a.at(k) - b.at(k)).norm() / b.at(k).norm());
  return worst;
}

double Db(double x) { return 20.0 * std::log10(x); }

// The example of SLICOT SB10ID's documentation (also ncfsyn.m's test): 6 states, 2 inputs,
// 3 outputs, D != 0, open-loop unstable.
lti::StateSpace Sb10idExample() {
  lti::StateSpace s;
  s.A.resize(6, 6);
  s.A << -1, 0, 4, 5, -3, -2, -2, 4, -7, -2, 0, 3, -6, 9, -5, 0, 2, -1, -8, 4, 7, -1, -3, 0, 2, 5,
      8, -9, 1, -4, 3, -5, 8, 0, 2, -6;
  s.B.resize(6, 2);
  s.B << -3, -4, 2, 0, -5, -7, 4, -6, -3, 9, 1, -2;
  s.C.resize(3, 6);
  s.C << 1, -1, 2, -4, 0, -3, -3, 0, 5, -1, 1, 1, -7, 5, 0, -8, 2, -2;
  s.D.resize(3, 2);
  s.D << 1, -2, 0, 4, 5, -3;
  return s;
}

// The example designed once, and Octave's ncfsyn once, for every test of the suite.
class LoopShapingExample : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    request_ = new v1::LoopShapingRequest(ExampleRequest());
    result_ = new v1::LoopShapingResult;
    design_status_ = new Status(Design(*request_, result_));
    if (!design_status_->ok()) return;
    plant_ = new lti::StateSpace(ReadModalPlant(request_->modes())->Realisation());
    grid_ = new Eigen::ArrayXd((Eigen::ArrayXd::LinSpaced(300, 0.0, std::log(5000.0))).exp());
  }

  void SetUp() override { ASSERT_TRUE(design_status_->ok()) << design_status_->ToString(); }

  static const v1::LoopShapingDesign& Designs(int i) {
    return i == 0 ? result_->classical() : result_->multivariable();
  }

  static v1::LoopShapingRequest* request_;
  static v1::LoopShapingResult* result_;
  static Status* design_status_;
  static lti::StateSpace* plant_;
  static Eigen::ArrayXd* grid_;
};

v1::LoopShapingRequest* LoopShapingExample::request_ = nullptr;
v1::LoopShapingResult* LoopShapingExample::result_ = nullptr;
Status* LoopShapingExample::design_status_ = nullptr;
lti::StateSpace* LoopShapingExample::plant_ = nullptr;
Eigen::ArrayXd* LoopShapingExample::grid_ = nullptr;

// One octave-cli run for both example designs and SLICOT's example (ctest runs every test in a
// process of its own, so only this test starts Octave).
TEST_F(LoopShapingExample, GammaAndControllersAgreeWithOctaveNcfsyn) {
  std::vector<testing::OctaveDesignInput> designs;
  for (int i = 0; i < 2; ++i)
    designs.push_back(
        {Designs(i).name(), *plant_, FromProto(Designs(i).w1()), FromProto(Designs(i).w2())});
  // The bare synthesis on SLICOT SB10ID's example (non-square, D != 0, unstable), no weights.
  designs.push_back({"sb10id_example", Sb10idExample(),
                     lti::StaticGain(Eigen::MatrixXd::Identity(2, 2)),
                     lti::StaticGain(Eigen::MatrixXd::Identity(3, 3))});
  const std::string dir = ::testing::TempDir() + "loop_shaping_octave";
  std::filesystem::create_directories(dir);
  StatusOr<std::vector<testing::OctaveDesignOutput>> octave =
      testing::RunOctaveNcfsyn(dir, designs, result_->gamma_factor(), *grid_);
  ASSERT_TRUE(octave.ok()) << octave.status().ToString();
  for (int i = 0; i < 2; ++i) {
    const v1::LoopShapingDesign& d = Designs(i);
    const testing::OctaveDesignOutput& o = (*octave)[i];
    SCOPED_TRACE(d.name());
    // gamma_min: ncfsyn's optimal loop has ||N||_inf = gamma_min exactly.
    EXPECT_NEAR(d.gamma_min(), o.gamma_min, 1e-6 * o.gamma_min);
    EXPECT_NEAR(d.gamma(), o.gamma_level, 1e-6 * o.gamma_level);
    // The four-block peak on the grid is a lower bound of the achieved norm and close to it.
    EXPECT_LE(d.achieved_gamma_grid(), o.gamma_achieved * (1.0 + 1e-6));
    EXPECT_GE(d.achieved_gamma_grid(), 0.98 * o.gamma_achieved);
    const frf::Frf c = *lti::FrequencyResponse(FromProto(d.controller()), *grid_);
    const frf::Frf ks = *lti::FrequencyResponse(FromProto(d.shaped_controller()), *grid_);
    EXPECT_LT(MaxRelativeDifference(c, o.controller), 1e-6);
    EXPECT_LT(MaxRelativeDifference(ks, o.shaped_controller), 1e-6);
    std::printf(
        "%-14s gamma_min %.12g (ncfsyn %.12g), gamma %.12g (%.12g); max rel. FRF "
        "difference C %.2e, K_s %.2e\n",
        d.name().c_str(), d.gamma_min(), o.gamma_min, d.gamma(), o.gamma_level,
        MaxRelativeDifference(c, o.controller), MaxRelativeDifference(ks, o.shaped_controller));
  }
  const testing::OctaveDesignOutput& o = (*octave)[2];
  NcfOptions options;
  options.gamma_factor = result_->gamma_factor();
  NcfSummary summary;
  StatusOr<lti::StateSpace> ks = NcfSynthesis(Sb10idExample(), options, &summary);
  ASSERT_TRUE(ks.ok()) << ks.status().ToString();
  EXPECT_NEAR(summary.gamma_min, o.gamma_min, 1e-6 * o.gamma_min);
  EXPECT_NEAR(summary.gamma, o.gamma_level, 1e-9 * o.gamma_level);
  EXPECT_LT(summary.control.relative_residual, 1e-12);
  EXPECT_LT(summary.filter.relative_residual, 1e-12);
  const frf::Frf k = *lti::FrequencyResponse(*ks, *grid_);
  EXPECT_LT(MaxRelativeDifference(k, o.shaped_controller), 1e-8);
  std::printf("SB10ID example: gamma_min %.12g (ncfsyn %.12g), K_s FRF within %.2e\n",
              summary.gamma_min, o.gamma_min, MaxRelativeDifference(k, o.shaped_controller));
}

TEST_F(LoopShapingExample, RiccatiResidualsAreBelow1e10) {
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(Designs(i).riccati_size(), 2);
    for (const v1::SolverSummary& s : Designs(i).riccati()) {
      EXPECT_EQ(s.termination(), "converged");
      EXPECT_LT(s.primal_residual(), 1e-10) << s.full_report();
    }
  }
  EXPECT_LT(result_->outcome().solver().primal_residual(), 1e-10);
}

TEST_F(LoopShapingExample, ClosedLoopsAreStableByEigenvaluesAndByNyquist) {
  for (int i = 0; i < 2; ++i) {
    const v1::LoopShapingDesign& d = Designs(i);
    SCOPED_TRACE(d.name());
    EXPECT_TRUE(d.closed_loop_stable());
    // The same closed loop built here from the returned controller: y = P (d - C y).
    StatusOr<lti::StateSpace> sp = lti::Feedback(*plant_, FromProto(d.controller()), -1);
    ASSERT_TRUE(sp.ok());
    const double abscissa =
        Eigen::EigenSolver<Eigen::MatrixXd>(sp->A, false).eigenvalues().real().maxCoeff();
    EXPECT_LT(abscissa, 0.0);
    EXPECT_NEAR(abscissa, d.closed_loop_abscissa_rad_s(), 1e-6 * std::abs(abscissa));
    ASSERT_EQ(d.nyquist_size(), 2);  // model and measured
    for (const v1::LoopShapingNyquist& n : d.nyquist()) {
      EXPECT_TRUE(n.stable()) << n.data();
      EXPECT_EQ(n.closed_loop_unstable_poles(), 0) << n.data();
      EXPECT_EQ(n.poles_at_origin(), 9) << n.data();  // 3 double integrators + 3 of W_11
    }
  }
  EXPECT_TRUE(result_->outcome().feasible()) << result_->outcome().explanation();
}

// B Section V: the multivariable weighting damps the first resonance (Table I) and lowers SP in
// [40, 200] Hz along its direction only (Fig. 10).
TEST_F(LoopShapingExample, MultivariableWeightingDampsOnlyTheTargetedDirection) {
  const v1::LoopShapingDesign& a = result_->classical();
  const v1::LoopShapingDesign& b = result_->multivariable();
  const double zeta_plant = result_->plant_targeted_pole().zeta();
  const double zeta_a = a.targeted_pole().zeta(), zeta_b = b.targeted_pole().zeta();
  std::printf("Table I          plant            classical        multivariable\n");
  std::printf("  this stage     zeta %.5f     zeta %.3f       zeta %.3f\n", zeta_plant, zeta_a,
              zeta_b);
  std::printf("  B on its stage zeta 0.00437     zeta 0.195       zeta 0.529\n");
  std::printf(
      "  poles [rad/s]  %.2f%+.1fj   %.1f%+.1fj   %.1f%+.1fj (B: -3.89+809j, "
      "-166+833j, -605+969j)\n",
      result_->plant_targeted_pole().re_rad_s(), result_->plant_targeted_pole().im_rad_s(),
      a.targeted_pole().re_rad_s(), a.targeted_pole().im_rad_s(), b.targeted_pole().re_rad_s(),
      b.targeted_pole().im_rad_s());
  EXPECT_NEAR(zeta_plant, 0.00437, 1e-12);
  EXPECT_GT(zeta_a, 5.0 * zeta_plant);  // the classical H-infinity design damps it already
  EXPECT_GT(zeta_b, 2.0 * zeta_a);      // the multivariable one much more
  EXPECT_GT(zeta_b - zeta_a, 0.2);

  const Eigen::ArrayXd grid =
      Eigen::Map<const Eigen::ArrayXd>(result_->freq_hz().data(), result_->freq_hz_size());
  const Eigen::MatrixXd sv_a = *ReadRealMatrix(a.sp_singular_values(), "a");
  const Eigen::MatrixXd sv_b = *ReadRealMatrix(b.sp_singular_values(), "b");
  const Eigen::MatrixXd other_a = *ReadRealMatrix(a.sp_other_singular_values(), "a");
  const Eigen::MatrixXd other_b = *ReadRealMatrix(b.sp_other_singular_values(), "b");
  double max_a = 0.0, max_b = 0.0, other_change_db = 0.0;
  int points = 0;
  for (int k = 0; k < grid.size(); ++k) {
    if (grid[k] < 40.0 || grid[k] > 200.0) continue;
    ++points;
    max_a = std::max(max_a, sv_a(k, 0));
    max_b = std::max(max_b, sv_b(k, 0));
    for (int i = 0; i < other_a.cols(); ++i)
      other_change_db = std::max(other_change_db, std::abs(Db(other_b(k, i)) - Db(other_a(k, i))));
  }
  std::printf(
      "max sigma(SP) in [40, 200] Hz: classical %.2f dB, multivariable %.2f dB; the other "
      "directions change by at most %.3f dB (%d grid points)\n",
      Db(max_a), Db(max_b), other_change_db, points);
  EXPECT_GT(points, 100);
  EXPECT_NEAR(Db(max_a), Db(a.sp_max_in_band()), 1e-9);
  EXPECT_LT(Db(max_b), Db(max_a) - 2.0);
  EXPECT_LT(other_change_db, 1.0);
}

TEST_F(LoopShapingExample, DecouplingsDiagonaliseTheirParts) {
  const ModalPlant plant = *ReadModalPlant(request_->modes());
  const Eigen::MatrixXd t_u1 = *ReadRealMatrix(result_->t_u1(), "t_u1");
  const Eigen::MatrixXd t_y1 = *ReadRealMatrix(result_->t_y1(), "t_y1");
  const Eigen::MatrixXd t_u2 = *ReadRealMatrix(result_->t_u2(), "t_u2");
  const Eigen::MatrixXd t_y2 = *ReadRealMatrix(result_->t_y2(), "t_y2");
  // Prop. 9: T_y1 P_rb T_u1 diagonal; Prop. 11: T_y2 P_flex(0) T_u2 diagonal.
  Eigen::MatrixXd rb = t_y1 * plant.RigidBodyResidue() * t_u1;
  Eigen::MatrixXd flex = t_y2 * plant.FlexibleStaticGain(0, 99) * t_u2;
  const double rb_scale = rb.norm(), flex_scale = flex.norm();
  rb.diagonal().setZero();
  flex.diagonal().setZero();
  EXPECT_LT(rb.norm(), 1e-14 * rb_scale);
  EXPECT_LT(flex.norm(), 1e-14 * flex_scale);
  EXPECT_LT(result_->assumption10_ratio(), 0.5);
  EXPECT_GT(result_->targeted_alignment(), 0.99);
}

TEST_F(LoopShapingExample, BiquadsReproduceTheDiscreteController) {
  for (int i = 0; i < 2; ++i) {
    const v1::LoopShapingDesign& d = Designs(i);
    EXPECT_EQ(d.controller_discrete().sample_time_s(), request_->sample_time_s());
    ASSERT_EQ(d.controller_biquads_size(), 9) << d.name();
    for (const v1::LoopShapingEntryFilter& f : d.controller_biquads())
      EXPECT_LT(f.max_relative_error(), 1e-6) << d.name() << " " << f.output() << f.input();
  }
}

TEST_F(LoopShapingExample, OutcomeCarriesTheHeadlineFigures) {
  const v1::DesignOutcome& o = result_->outcome();
  EXPECT_NE(o.report().find("Table I"), std::string::npos);
  bool damping = false;
  for (const v1::Metric& m : o.metrics())
    if (m.name() == "targeted_pole_damping") {
      damping = true;
      EXPECT_EQ(m.before(), result_->classical().targeted_pole().zeta());
      EXPECT_EQ(m.after(), result_->multivariable().targeted_pole().zeta());
    }
  EXPECT_TRUE(damping);
}

// ---- the CLI and bad input ----------------------------------------------------------------------

int RunCommand(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(LoopShapingCli, ExampleRequestThroughTheCli) {
  const std::string out = ::testing::TempDir() + "loop_shaping_cli_result.json";
  std::filesystem::remove(out);
  ASSERT_EQ(RunCommand(std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune design loop_shaping " +
                       "--local --request " + kExample + " --plugin-dir " + SERVOTUNE_PLUGIN_DIR +
                       " --out " + out + " > /dev/null"),
            0);
  v1::LoopShapingResult result;
  ASSERT_TRUE(ReadJsonFile(out, &result).ok());
  EXPECT_TRUE(result.outcome().feasible());
  EXPECT_GT(result.multivariable().targeted_pole().zeta(),
            result.classical().targeted_pole().zeta());
}

struct BadInput {
  const char* what;
  void (*mutate)(v1::LoopShapingRequest*);
  const char* field;
  const char* says;  // a piece of the message
};

TEST(LoopShapingInput, BadInputIsRejectedNamingTheField) {
  const v1::LoopShapingRequest good = ExampleRequest();
  const BadInput cases[] = {
      {"non-square",
       [](v1::LoopShapingRequest* r) { r->mutable_modes(4)->mutable_c()->RemoveLast(); },
       "modes[4].c", "square"},
      {"no rigid-body modes",
       [](v1::LoopShapingRequest* r) {
         for (int i = 0; i < 3; ++i) {
           r->mutable_modes(i)->set_omega_hz(1.0 + i);
           r->mutable_modes(i)->set_zeta(0.01);
         }
       },
       "modes", "rigid-body"},
      {"rigid-body modes of rank 2",
       [](v1::LoopShapingRequest* r) { r->mutable_modes()->DeleteSubrange(2, 1); }, "modes",
       "rank 2"},
      {"f_1 >= f_2", [](v1::LoopShapingRequest* r) { r->set_crossover_low_hz(28.0); },
       "crossover_low_hz", "not below"},
      {"f_3 <= f_2", [](v1::LoopShapingRequest* r) { r->set_damping_band_high_hz(20.0); },
       "damping_band_high_hz", "not above"},
      {"band above Nyquist", [](v1::LoopShapingRequest* r) { r->set_sample_time_s(1.0 / 400.0); },
       "damping_band_high_hz", "Nyquist"},
      {"Assumption 10 violated",
       [](v1::LoopShapingRequest* r) {
         for (int i = 6; i < r->modes_size(); ++i)
           for (int k = 0; k < 3; ++k) r->mutable_modes(i)->set_b(k, 40.0 * r->modes(i).b(k));
       },
       "modes", "Assumption 10"},
      {"gamma factor 1", [](v1::LoopShapingRequest* r) { r->set_gamma_factor(1.0); },
       "gamma_factor", "not > 1"},
      {"undamped flexible mode",
       [](v1::LoopShapingRequest* r) { r->mutable_modes(5)->set_zeta(0); }, "modes[5].zeta",
       "zeta > 0"},
      {"crossover outside [f_1, f_2]", [](v1::LoopShapingRequest* r) { r->set_crossover_hz(40); },
       "crossover_hz", "outside"},
      {"measured 2 x 2",
       [](v1::LoopShapingRequest* r) {
         v1::FrequencyResponse m;
         m.add_freq_hz(1.0);
         m.set_outputs(2);
         m.set_inputs(2);
         for (int i = 0; i < 4; ++i) {
           m.add_re(1.0);
           m.add_im(0.0);
         }
         *r->mutable_measured() = m;
       },
       "measured", "3 x 3"},
      {"NaN in b", [](v1::LoopShapingRequest* r) { r->mutable_modes(1)->set_b(2, NAN); },
       "modes[1].b[2]", "not finite"},
  };
  for (const BadInput& c : cases) {
    v1::LoopShapingRequest r = good;
    c.mutate(&r);
    v1::LoopShapingResult result;
    const Status s = Design(r, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.what << ": " << s.ToString();
    EXPECT_EQ(s.field(), c.field) << c.what << ": " << s.ToString();
    EXPECT_NE(s.message().find(c.says), std::string::npos) << c.what << ": " << s.ToString();
  }
}

}  // namespace
}  // namespace servotune::loop_shaping
