// The mode_shape plugin (DESIGN.md §3.3): the angle parameterisation (H 23) and T_in (11) against
// their definitions, J (22) on analytic rank-one modes, and the beam fixtures of
// clients/sim/make_beam.py, whose true mode shapes come from the beam's physics (the free-free
// mode shape functions at the actuator positions), not from this plugin.
#include "mode_shape.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "servotune/sdk/frf.h"
#include "servotune/sdk/ga/ga.h"
#include "servotune/sdk/json.h"

namespace servotune::mode_shape {
namespace {

const std::string kData = std::string(SERVOTUNE_SOURCE_DIR) + "/tests/data/mode_shape/";
const std::string kCli = std::string(SERVOTUNE_BINARY_DIR) + "/bin/servotune";
constexpr double kDeg = 180.0 / EIGEN_PI;

struct TrueMode {
  double frequency_hz;
  Eigen::VectorXd shape;
  std::vector<double> angles_deg;
};

// *_truth.json: {"modes": [{"frequency_hz", "mode_shape": [...], "angles_deg": [...]}]}, read
// with protobuf's JSON parser into a Struct-free form: the fields are simple enough to scan.
std::vector<TrueMode> ReadTruth(const std::string& name) {
  std::ifstream in(kData + name);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<TrueMode> modes;
  auto numbers = [&](size_t at) {
    std::vector<double> v;
    const size_t open = text.find('[', at), close = text.find(']', at);
    std::stringstream list(text.substr(open + 1, close - open - 1));
    std::string item;
    while (std::getline(list, item, ',')) v.push_back(std::stod(item));
    return v;
  };
  for (size_t at = text.find("\"frequency_hz\""); at != std::string::npos;
       at = text.find("\"frequency_hz\"", at + 1)) {
    TrueMode m;
    m.frequency_hz = std::stod(text.substr(text.find(':', at) + 1));
    const std::vector<double> shape = numbers(text.find("\"mode_shape\"", at));
    m.shape = Eigen::Map<const Eigen::VectorXd>(shape.data(), static_cast<int>(shape.size()));
    m.angles_deg = numbers(text.find("\"angles_deg\"", at));
    modes.push_back(m);
  }
  return modes;
}

v1::ModeShapeRequest ReadRequest(const std::string& name) {
  v1::ModeShapeRequest request;
  const Status s = ReadJsonFile(kData + name, &request);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return request;
}

// 1 % complex noise: every entry times (1 + 0.01 (n1 + j n2) / sqrt 2), n standard normal.
void AddNoise(v1::FrequencyResponse* frf, uint64_t seed) {
  ga::Random random(seed);
  for (int i = 0; i < frf->re_size(); ++i) {
    const std::complex<double> h(frf->re(i), frf->im(i));
    const std::complex<double> e(random.Normal(), random.Normal());
    const std::complex<double> noisy = h * (1.0 + 0.01 / std::sqrt(2.0) * e);
    frf->set_re(i, noisy.real());
    frf->set_im(i, noisy.imag());
  }
}

double AngleBetweenDeg(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * kDeg;
}

Eigen::VectorXd Shape(const v1::ModeShapeMode& m) {
  return Eigen::Map<const Eigen::VectorXd>(m.mode_shape().data(), m.mode_shape_size());
}

// ---- H (23), (11), (22) -----------------------------------------------------------------------

TEST(ModeShape, AnglesFollowEquation23AndInvert) {
  // n = 3 written out: b = [cos t1 cos t2, sin t2 cos t1, sin t1].
  const Eigen::Vector2d t(0.3, -1.1);
  const Eigen::VectorXd b = ShapeFromAngles(t);
  EXPECT_NEAR(b(0), std::cos(t(0)) * std::cos(t(1)), 1e-15);
  EXPECT_NEAR(b(1), std::sin(t(1)) * std::cos(t(0)), 1e-15);
  EXPECT_NEAR(b(2), std::sin(t(0)), 1e-15);
  for (int n = 2; n <= 7; ++n) {
    Eigen::VectorXd theta = Eigen::VectorXd::LinSpaced(n - 1, -1.2, 1.3);
    const Eigen::VectorXd shape = ShapeFromAngles(theta);
    EXPECT_NEAR(shape.norm(), 1.0, 1e-14);
    EXPECT_NEAR((AnglesFromShape(shape) - theta).cwiseAbs().maxCoeff(), 0.0, 1e-12) << n;
    // -b is the same direction and gives the same angles.
    EXPECT_NEAR((AnglesFromShape(-3.0 * shape) - theta).cwiseAbs().maxCoeff(), 0.0, 1e-12) << n;
  }
}

TEST(ModeShape, TransformationIsBAndAnOrthonormalKernel) {
  for (const Eigen::VectorXd& b : {Eigen::VectorXd(Eigen::Vector2d(0.6, -0.8)),
                                   Eigen::VectorXd(Eigen::Vector4d(-0.5, 0.5, 0.5, -0.5)),
                                   Eigen::VectorXd(Eigen::VectorXd::Unit(5, 0))}) {
    const Eigen::MatrixXd t = Transformation(b);
    const int n = static_cast<int>(b.size());
    EXPECT_NEAR((t.col(0) - b).norm(), 0.0, 1e-15);
    EXPECT_NEAR((t.transpose() * t - Eigen::MatrixXd::Identity(n, n)).norm(), 0.0, 1e-14);
    // The directional notch T diag(N, I) T^-1 = I + (N - 1) b b^T.
    const std::complex<double> notch(0.1, -0.3);
    Eigen::MatrixXcd diag = Eigen::MatrixXcd::Identity(n, n);
    diag(0, 0) = notch;
    const Eigen::MatrixXcd directional = t * diag * t.inverse();
    const Eigen::MatrixXcd expected =
        Eigen::MatrixXcd::Identity(n, n) + (notch - 1.0) * b * b.transpose();
    EXPECT_NEAR((directional - expected).norm(), 0.0, 1e-14);
  }
}

TEST(ModeShapeCost, VanishesOnlyAtTheModeShapeOfARankOneMode) {
  // H = c b^T g: every column of H T_in but the first is c (b^T k_l) g = 0 exactly at b.
  const Eigen::Vector3d b = Eigen::Vector3d(0.3, -0.9, 0.2).normalized();
  const Eigen::Vector4d c(1.0, 0.5, -0.7, 0.2);
  const std::complex<double> g(0.0, -40.0);
  const Eigen::MatrixXcd h = g * (c * b.transpose()).cast<std::complex<double>>();
  const ModeShapeCost input({h}, Side::kInput);
  EXPECT_EQ(input.size(), 3);
  EXPECT_NEAR(input.AtShape(b), 0.0, 1e-12);
  EXPECT_NEAR(input(AnglesFromShape(b)), 0.0, 1e-12);
  // Off the shape: J = sum_k sum_l |c_k g (b^T k_l)| with k_l the kernel columns of the shape
  // tried, computed here from Transformation() independently of the cost's own Householder.
  const Eigen::Vector3d other = Eigen::Vector3d(0.4, -0.8, 0.3).normalized();
  const Eigen::MatrixXcd m = h * Transformation(other);
  EXPECT_NEAR(input.AtShape(other), m.rightCols(2).cwiseAbs().sum(), 1e-12);
  EXPECT_GT(input.AtShape(other), 1.0);
  // The output side is the input side of the transpose: c is found.
  const ModeShapeCost output({h}, Side::kOutput);
  EXPECT_EQ(output.size(), 4);
  EXPECT_NEAR(output.AtShape(c.normalized()), 0.0, 1e-12);
  // And the search finds both.
  ModeShapeOptions options;
  const ModeShapeEstimate in = EstimateModeShape(input, options);
  const ModeShapeEstimate out = EstimateModeShape(output, options);
  EXPECT_LT(AngleBetweenDeg(in.shape, b), 1e-4);
  EXPECT_LT(AngleBetweenDeg(out.shape, c), 1e-4);
  EXPECT_GE(in.shape(0), 0.0);
  EXPECT_GT(in.cost_axis_aligned, 1.0);
}

// ---- the 2 x 2 beam (H §5) --------------------------------------------------------------------

class Beam2x2 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    truth_ = new std::vector<TrueMode>(ReadTruth("beam_2x2_truth.json"));
    request_ = new v1::ModeShapeRequest(ReadRequest("beam_2x2_request.json"));
    result_ = new v1::ModeShapeResult;
    status_ = new Status(Design(*request_, result_));
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete request_;
    delete result_;
    delete status_;
  }
  static std::vector<TrueMode>* truth_;
  static v1::ModeShapeRequest* request_;
  static v1::ModeShapeResult* result_;
  static Status* status_;
};
std::vector<TrueMode>* Beam2x2::truth_ = nullptr;
v1::ModeShapeRequest* Beam2x2::request_ = nullptr;
v1::ModeShapeResult* Beam2x2::result_ = nullptr;
Status* Beam2x2::status_ = nullptr;

TEST_F(Beam2x2, FindsTheThreeResonancesThatEnterTheCircle) {
  ASSERT_TRUE(status_->ok()) << status_->ToString();
  ASSERT_EQ(truth_->size(), 3u);
  ASSERT_EQ(result_->modes_size(), 3) << result_->outcome().report();
  for (int i = 0; i < 3; ++i) {
    // The peak lies between grid lines 0.35 % apart; the background moves it a little.
    EXPECT_NEAR(result_->modes(i).frequency_hz(), (*truth_)[i].frequency_hz,
                0.003 * (*truth_)[i].frequency_hz);
  }
}

TEST_F(Beam2x2, AnglesWithinHalfADegreeNoiseFree) {
  ASSERT_EQ(result_->modes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    const auto& m = result_->modes(i);
    ASSERT_EQ(m.angles_deg_size(), 1);
    EXPECT_NEAR(m.angles_deg(0), (*truth_)[i].angles_deg[0], 0.5) << "mode " << i;
    EXPECT_LT(AngleBetweenDeg(Shape(m), (*truth_)[i].shape), 0.5);
    // The direction found beats every actuator axis by far.
    EXPECT_LT(m.cost(), 0.1 * m.cost_axis_aligned());
  }
}

TEST_F(Beam2x2, ResonanceLeavesTheSecondColumnByMoreThan20Db) {
  ASSERT_EQ(result_->modes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(result_->modes(i).removed_from_other_columns_db(), -20.0) << "mode " << i;
    EXPECT_LT(result_->modes(i).other_columns_db(), -20.0) << "mode " << i;
  }
}

// The same claim from the fixture's physics, not from the plugin's own metric: the modal term of
// mode i in H is c_i b_i' g_i(s) with b_i the beam's true input shape, so in H T_in,i it is
// c_i (b_i' T_in,i) g_i(s): column l carries it with the weight |b_i' T e_l|. Against the largest
// weight it had in H (max_l |b_i,l|), column 2 of H T_in,i must carry it 20 dB lower.
TEST_F(Beam2x2, TrueModalTermLeavesTheSecondColumnOfHTByMoreThan20Db) {
  ASSERT_EQ(result_->modes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    const v1::RealMatrix& t = result_->modes(i).transformation();
    ASSERT_EQ(t.rows(), 2u);
    ASSERT_EQ(t.cols(), 2u);
    const Eigen::Matrix2d T =
        Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(t.data().data());
    const Eigen::VectorXd& b = (*truth_)[i].shape;
    const Eigen::RowVector2d weights = b.transpose() * T;
    const double removed_db = 20.0 * std::log10(std::abs(weights(1)) / b.cwiseAbs().maxCoeff());
    EXPECT_LT(removed_db, -20.0) << "mode " << i;
    // The first column keeps the mode (T_in,i is orthonormal: |b' T e_1| = cos of the angle error).
    EXPECT_GT(std::abs(weights(0)), 0.999) << "mode " << i;
  }
}

TEST_F(Beam2x2, DirectionalNotchesMeetTheCircleAndNoNotchesDoNot) {
  ASSERT_TRUE(status_->ok());
  EXPECT_LT(result_->loci_distance_before(), 0.5);
  EXPECT_GE(result_->loci_distance_after(), 0.5 * (1 - 1e-9)) << result_->outcome().report();
  EXPECT_TRUE(result_->outcome().feasible()) << result_->outcome().explanation();
  EXPECT_EQ(result_->notch_order_directional(), 6u);
  EXPECT_EQ(result_->notch_order_conventional(), 12u);
  EXPECT_EQ(result_->conventional_notches_size(), 6);
  for (const auto& m : result_->modes()) {
    const auto& n = m.notch();
    EXPECT_GT(n.zeta_den(), 0.0);
    EXPECT_LE(n.zeta_num(), n.zeta_den());
    EXPECT_NEAR(n.depth_db(), -20 * std::log10(n.zeta_num() / n.zeta_den()), 1e-9);
    // Three forms: continuous, discrete at the request's 1e-4 s, FRF on the grid.
    EXPECT_EQ(n.filter().continuous().family(), "notch");
    EXPECT_EQ(n.filter().discrete().sample_time_s(), 1e-4);
    EXPECT_EQ(n.filter().discrete().sections_size(), 1);
    EXPECT_EQ(n.filter().frf().freq_hz_size(), request_->plant().freq_hz_size());
  }
}

TEST_F(Beam2x2, TheNotchesAsReturnedGiveTheLociDistanceReported) {
  // Rebuild L = T_y H prod_i (I + (N_i - 1) b_i b_i^T) T_u C from the result's own filter FRFs (the
  // discrete notches as implemented) and recompute min |1 + lambda| by a plain eigen solve.
  auto plant = frf::FromProto(request_->plant());
  auto controller = frf::FromProto(request_->controller());
  ASSERT_TRUE(plant.ok() && controller.ok());
  Eigen::Matrix2d t_y, t_u;
  t_y << 1, 1, 3, -1;
  t_u = t_y.inverse();
  double worst = 1e300;
  for (int k = 0; k < plant->points(); ++k) {
    Eigen::MatrixXcd d = Eigen::MatrixXcd::Identity(2, 2);
    for (const auto& m : result_->modes()) {
      const auto& frf = m.notch().filter().frf();
      const std::complex<double> n(frf.re(k), frf.im(k));
      const Eigen::Vector2d b = Shape(m);
      d = d * (Eigen::MatrixXcd::Identity(2, 2) +
               (n - 1.0) * (b * b.transpose()).cast<std::complex<double>>());
    }
    const Eigen::MatrixXcd l = t_y * plant->at(k) * d * t_u * controller->at(k);
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(l);
    worst = std::min(worst, (es.eigenvalues().array() + 1.0).abs().minCoeff());
  }
  EXPECT_NEAR(worst, result_->loci_distance_after(), 1e-9);
}

TEST_F(Beam2x2, WithOnePercentNoiseAnglesWithinTwoDegrees) {
  v1::ModeShapeRequest noisy = *request_;
  AddNoise(noisy.mutable_plant(), 2014);
  v1::ModeShapeResult result;
  ASSERT_TRUE(Design(noisy, &result).ok());
  ASSERT_EQ(result.modes_size(), 3) << result.outcome().report();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(result.modes(i).angles_deg(0), (*truth_)[i].angles_deg[0], 2.0) << "mode " << i;
  }
}

TEST_F(Beam2x2, SameSeedSameResultAndTheSeedIsRecorded) {
  v1::ModeShapeResult again;
  ASSERT_TRUE(Design(*request_, &again).ok());
  v1::ModeShapeResult a = *result_;
  a.mutable_outcome()->clear_report();
  again.mutable_outcome()->clear_report();
  a.clear_solve_time_s();
  again.clear_solve_time_s();
  for (auto* r : {&a, &again}) {
    for (auto& m : *r->mutable_modes()) {
      m.mutable_search()->clear_solve_time_s();
      m.mutable_search()->clear_full_report();
      m.mutable_refinement()->clear_solve_time_s();
      m.mutable_refinement()->clear_full_report();
    }
    r->mutable_outcome()->mutable_solver()->clear_solve_time_s();
    r->mutable_outcome()->mutable_solver()->clear_full_report();
    r->mutable_outcome()->mutable_solver()->clear_message();
  }
  google::protobuf::util::MessageDifferencer differencer;
  std::string differences;
  differencer.ReportDifferencesToString(&differences);
  EXPECT_TRUE(differencer.Compare(a, again)) << differences;
  EXPECT_EQ(result_->seed(), 1u);
  EXPECT_EQ(result_->population(), 100u);
  EXPECT_EQ(result_->generations(), 20u);
  EXPECT_NE(result_->outcome().report().find("seed 1"), std::string::npos);
  // Another seed: another search path, the same directions.
  v1::ModeShapeRequest other = *request_;
  other.mutable_ga()->set_seed(99);
  v1::ModeShapeResult r;
  ASSERT_TRUE(Design(other, &r).ok());
  EXPECT_EQ(r.seed(), 99u);
  ASSERT_EQ(r.modes_size(), 3);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r.modes(i).angles_deg(0), result_->modes(i).angles_deg(0), 0.01);
}

TEST_F(Beam2x2, OutputSideFindsTheCollocatedOutputShapes) {
  // Collocated actuators and sensors: c_i = b_i.
  v1::ModeShapeRequest request = *request_;
  request.set_side(v1::ModeShapeRequest::OUTPUT);
  request.set_refine(false);  // also: the GA alone
  v1::ModeShapeResult result;
  ASSERT_TRUE(Design(request, &result).ok());
  EXPECT_EQ(result.side(), "output");
  EXPECT_EQ(result.refinement(), "none");
  ASSERT_EQ(result.modes_size(), 3);
  for (int i = 0; i < 3; ++i) {
    // 100 x 20 generations on one angle in [-180, 180] deg: the GA alone gets within a degree.
    EXPECT_LT(AngleBetweenDeg(Shape(result.modes(i)), (*truth_)[i].shape), 1.0) << i;
    EXPECT_EQ(result.modes(i).refinement().termination(), "skipped");
  }
  EXPECT_GT(result.loci_distance_after(), result.loci_distance_before());
}

TEST_F(Beam2x2, ThePapersSingleLineIsBiasedOnThisBeam) {
  // README: with one line the background bends the minimiser of J (22); the mean-removed lines
  // do not. Both stay within the tolerances of this fixture; the single line is the worse one.
  v1::ModeShapeRequest request = *request_;
  request.set_lines_per_mode(1);
  v1::ModeShapeResult single;
  ASSERT_TRUE(Design(request, &single).ok());
  ASSERT_EQ(single.modes_size(), 3);
  double error_single = 0.0, error_lines = 0.0;
  for (int i = 0; i < 3; ++i) {
    error_single = std::max(error_single,
                            std::abs(single.modes(i).angles_deg(0) - (*truth_)[i].angles_deg[0]));
    error_lines = std::max(error_lines,
                           std::abs(result_->modes(i).angles_deg(0) - (*truth_)[i].angles_deg[0]));
  }
  EXPECT_GT(error_single, error_lines);
  EXPECT_EQ(single.modes(0).line_frequencies_hz_size(), 1);
  EXPECT_EQ(result_->modes(0).line_frequencies_hz_size(), 9);
}

// ---- the 6 x 6 beam: eq. 23 in five dimensions ------------------------------------------------

TEST(Beam6x6, ModeShapesWithinOneDegree) {
  const std::vector<TrueMode> truth = ReadTruth("beam_6x6_truth.json");
  const v1::ModeShapeRequest request = ReadRequest("beam_6x6_request.json");
  v1::ModeShapeResult result;
  const Status s = Design(request, &result);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(result.modes_size(), static_cast<int>(truth.size()));
  for (size_t i = 0; i < truth.size(); ++i) {
    const auto& m = result.modes(static_cast<int>(i));
    EXPECT_EQ(m.angles_deg_size(), 5);
    EXPECT_LT(AngleBetweenDeg(Shape(m), truth[i].shape), 1.0) << "mode " << i;
    EXPECT_EQ(m.transformation().rows(), 6u);
  }
  EXPECT_EQ(result.notch_order_directional(), 8u);
  EXPECT_EQ(result.notch_order_conventional(), 48u);
  EXPECT_GE(result.loci_distance_after(), result.loci_distance_before());
}

// ---- the CLI and bad input ----------------------------------------------------------------------

int RunCommand(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(ModeShapeCli, ExampleRequestThroughTheCli) {
  const std::string out = ::testing::TempDir() + "mode_shape_cli_result.json";
  std::filesystem::remove(out);
  ASSERT_EQ(RunCommand(kCli + " design mode_shape --local --request " +
                       std::string(SERVOTUNE_SOURCE_DIR) +
                       "/deploy/examples/mode_shape_request.json --plugin-dir " +
                       SERVOTUNE_PLUGIN_DIR + " --out " + out + " > /dev/null"),
            0);
  v1::ModeShapeResult result;
  ASSERT_TRUE(ReadJsonFile(out, &result).ok());
  EXPECT_EQ(result.modes_size(), 3);
  EXPECT_TRUE(result.outcome().feasible());
  EXPECT_NE(result.outcome().report().find("Directional notch filters"), std::string::npos);
}

struct BadInput {
  const char* what;
  void (*mutate)(v1::ModeShapeRequest*);
  const char* field;
};

TEST(ModeShapeInput, BadInputIsRejectedNamingTheField) {
  const v1::ModeShapeRequest good = ReadRequest("beam_2x2_request.json");
  const BadInput cases[] = {
      {"no plant", [](v1::ModeShapeRequest* r) { r->clear_plant(); }, "plant"},
      {"NaN in the plant", [](v1::ModeShapeRequest* r) { r->mutable_plant()->set_re(5, NAN); },
       "plant.re"},
      {"grids differ",
       [](v1::ModeShapeRequest* r) {
         r->mutable_controller()->set_freq_hz(3, r->controller().freq_hz(3) * 1.001);
       },
       "controller.freq_hz[3]"},
      {"t_y short", [](v1::ModeShapeRequest* r) { r->mutable_t_y()->mutable_data()->RemoveLast(); },
       "t_y.data"},
      {"t_u NaN", [](v1::ModeShapeRequest* r) { r->mutable_t_u()->set_data(2, NAN); },
       "t_u.data[2]"},
      {"t_u wrong rows",
       [](v1::ModeShapeRequest* r) {
         r->mutable_t_u()->set_rows(1);
         r->mutable_t_u()->set_cols(4);
       },
       "t_u.rows"},
      {"t_u singular",
       [](v1::ModeShapeRequest* r) {
         // [[1, 2], [2, 4]]: two loops driving the actuators in one direction.
         auto* t = r->mutable_t_u();
         t->set_rows(2);
         t->set_cols(2);
         t->clear_data();
         for (double v : {1.0, 2.0, 2.0, 4.0}) t->add_data(v);
       },
       "t_u"},
      {"mode outside the grid", [](v1::ModeShapeRequest* r) { r->add_mode_frequencies_hz(5000); },
       "mode_frequencies_hz[0]"},
      {"modes not increasing",
       [](v1::ModeShapeRequest* r) {
         r->add_mode_frequencies_hz(179);
         r->add_mode_frequencies_hz(99);
       },
       "mode_frequencies_hz[1]"},
      {"mode above Nyquist",
       [](v1::ModeShapeRequest* r) {
         r->add_mode_frequencies_hz(600);
         r->set_sample_time_s(1e-3);
       },
       "mode_frequencies_hz[0]"},
      {"too many lines", [](v1::ModeShapeRequest* r) { r->set_lines_per_mode(100000); },
       "lines_per_mode"},
      {"negative radius", [](v1::ModeShapeRequest* r) { r->set_circle_radius(-0.5); },
       "circle_radius"},
      {"population of one", [](v1::ModeShapeRequest* r) { r->mutable_ga()->set_population(1); },
       "ga.population"},
      {"generations beyond int",
       [](v1::ModeShapeRequest* r) { r->mutable_ga()->set_generations(4000000000u); },
       "ga.generations"},
      {"too many evaluations",
       [](v1::ModeShapeRequest* r) {
         r->mutable_ga()->set_population(100000);
         r->mutable_ga()->set_generations(1000);
       },
       "ga.generations"},
      {"negative sample time", [](v1::ModeShapeRequest* r) { r->set_sample_time_s(-1); },
       "sample_time_s"},
  };
  for (const auto& bad : cases) {
    v1::ModeShapeRequest request = good;
    request.set_lines_per_mode(1);
    bad.mutate(&request);
    v1::ModeShapeResult result;
    const Status s = Design(request, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad.what << ": " << s.ToString();
    EXPECT_EQ(s.field().rfind(bad.field, 0), 0u) << bad.what << ": " << s.ToString();
  }
  // A SISO plant has no direction to search.
  v1::ModeShapeRequest siso;
  frf::Frf p(Eigen::ArrayXd::LinSpaced(20, 1, 20), 1, 1);
  p.values.setOnes();
  frf::ToProto(p, siso.mutable_plant());
  frf::ToProto(p, siso.mutable_controller());
  v1::ModeShapeResult result;
  EXPECT_EQ(Design(siso, &result).field(), "plant.inputs");
}

}  // namespace
}  // namespace servotune::mode_shape
