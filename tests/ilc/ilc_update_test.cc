// The ILC update (M 5.34-5.38, 1.12) against the thesis's dense formulas computed here with the
// lifted matrices formed explicitly, the process sensitivity against the closed-loop equations,
// the constrained update against its limits, and the plugin's input validation.
#include <gtest/gtest.h>

#include <cmath>

#include "basis_update.h"
#include "ilc.h"
#include "lifted_update.h"
#include "process_sensitivity.h"
#include "servotune/sdk/lti/filters.h"

namespace servotune::ilc {
namespace {

constexpr double kTs = 1.0 / 128;

lti::BiquadCascade PdController(double mass, double crossover_hz) {
  auto pid = lti::PidController::FromCrossover(
      crossover_hz, 1.0 / (mass * std::pow(2 * M_PI * crossover_hz, 2)), 3.0, 3.0, 0.0);
  EXPECT_TRUE(pid.ok()) << pid.status().ToString();
  auto k = pid->Discrete(kTs);
  EXPECT_TRUE(k.ok());
  return *k;
}

ProcessSensitivity Axis(double mass, bool feedback) {
  auto plant = ProcessSensitivity::RigidBody(mass, 0.1 * mass, 0.0, kTs);
  EXPECT_TRUE(plant.ok());
  auto sg = ProcessSensitivity::Create(
      *plant, feedback ? std::optional(PdController(mass, 5.0)) : std::nullopt, "axis");
  EXPECT_TRUE(sg.ok()) << sg.status().ToString();
  return *sg;
}

// The lifted N x N SG of an axis, column m = SG e_m (lower-triangular Toeplitz).
Eigen::MatrixXd Lifted(const ProcessSensitivity& sg, int n) {
  Eigen::MatrixXd j(n, n);
  for (int m = 0; m < n; ++m) j.col(m) = sg.Apply(Eigen::VectorXd::Unit(n, m));
  return j;
}

TEST(ProcessSensitivity, SatisfiesTheClosedLoopEquations) {
  const double mass = 2.0;
  auto plant = ProcessSensitivity::RigidBody(mass, 0.3, 1.5, kTs);
  ASSERT_TRUE(plant.ok());
  const lti::BiquadCascade k = PdController(mass, 5.0);
  auto sg = ProcessSensitivity::Create(*plant, k, "axis");
  ASSERT_TRUE(sg.ok());
  const int n = 200;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (int t = 10; t < 60; ++t) u[t] = std::sin(0.2 * t);
  const Eigen::VectorXd y = sg->Apply(u);
  // y = G (u + K (0 - y)), with G strictly proper (y[k] from inputs before k).
  const Eigen::VectorXd input = u + k.Filter(-y);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  for (int t = 0; t < n; ++t) {
    EXPECT_NEAR((plant->C * x)(0), y[t], 1e-12) << t;
    x = plant->A * x + plant->B * input[t];
  }
  // The transpose by time reversal: <SG u, v> = <u, SG' v>.
  const Eigen::VectorXd v = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  EXPECT_NEAR(y.dot(v), u.dot(sg->ApplyTranspose(v)), 1e-10 * std::abs(y.dot(v)));
}

struct TwoAxisCase {
  std::vector<ProcessSensitivity> model = {Axis(2.0, true), Axis(0.2, true)};
  BasisFunctions basis;
  int n = 96;
  TwoAxisCase() {
    std::vector<ReferenceSamples> reference(2, ReferenceSamples::Zero(n, 4));
    for (int k = 0; k < n; ++k) {
      const double t = k * kTs;
      // Smooth references on both outputs with their derivatives.
      reference[0].row(k) << std::sin(3 * t), 3 * std::cos(3 * t), -9 * std::sin(3 * t),
          -27 * std::cos(3 * t);
      reference[1].row(k) << t * t, 2 * t, 2, 0;
    }
    auto b = MakeBasisFunctions(reference, {0, 1, 2, 4}, Differentiator::kMultirateZoh, kTs);
    EXPECT_TRUE(b.ok()) << b.status().ToString();
    basis = *b;
  }
};

TEST(BasisUpdate, MatchesTheDenseNormOptimalFormulas) {
  TwoAxisCase c;
  const int n = c.n;
  const std::vector<ParameterIndex> parameters = Parameterization(Structure::kFull, 2, 4);
  const int p = static_cast<int>(parameters.size());
  ASSERT_EQ(p, 16);
  Weights w{Eigen::Vector2d(1.0, 3.0), Eigen::Vector2d(1e-9, 2e-9), Eigen::Vector2d(4e-8, 1e-8),
            Eigen::Vector4d(0.0, 1e-9, 0.0, 2e-9), Eigen::Vector4d(1e-8, 0.0, 0.0, 3e-8)};
  Eigen::VectorXd theta_j = Eigen::VectorXd::LinSpaced(p, -0.5, 0.7);
  Eigen::MatrixXd e_j(2, n);
  for (int k = 0; k < n; ++k) e_j.col(k) << 1e-4 * std::sin(0.1 * k), 3e-5 * std::cos(0.07 * k);
  BasisUpdateOptions options;
  auto update = UpdateParameters(parameters, c.basis, c.model, w, theta_j, e_j, options);
  ASSERT_TRUE(update.ok()) << update.status().ToString();
  EXPECT_EQ(update->rank, p);

  // Dense: Psi (2N x p), SG = blockdiag(J_1, J_2), W_* = diagonal (2N).
  Eigen::MatrixXd psi = Eigen::MatrixXd::Zero(2 * n, p);
  for (int q = 0; q < p; ++q) {
    const ParameterIndex& at = parameters[q];
    psi.block(at.input * n, q, n, 1) = c.basis.psi[at.output].col(at.basis);
  }
  Eigen::MatrixXd sg = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  sg.topLeftCorner(n, n) = Lifted(c.model[0], n);
  sg.bottomRightCorner(n, n) = Lifted(c.model[1], n);
  auto diag = [&](const Eigen::VectorXd& v) {
    Eigen::VectorXd d(2 * n);
    d << Eigen::VectorXd::Constant(n, v[0]), Eigen::VectorXd::Constant(n, v[1]);
    return Eigen::MatrixXd(d.asDiagonal());
  };
  const Eigen::MatrixXd we = diag(w.error), wff = diag(w.feedforward),
                        wdff = diag(w.feedforward_change);
  const Eigen::MatrixXd h = sg.transpose() * we * sg;
  // The per-basis diagonals: D(p, p) = w_b(p) |psi_p|^2 next to Psi'W_ff Psi and Psi'W_dff Psi.
  Eigen::VectorXd d_ff(p), d_dff(p);
  for (int q = 0; q < p; ++q) {
    d_ff[q] = w.feedforward_basis[parameters[q].basis] * psi.col(q).squaredNorm();
    d_dff[q] = w.feedforward_change_basis[parameters[q].basis] * psi.col(q).squaredNorm();
  }
  const Eigen::MatrixXd p_dff = psi.transpose() * wdff * psi + Eigen::MatrixXd(d_dff.asDiagonal());
  const Eigen::MatrixXd a =
      psi.transpose() * (h + wff) * psi + Eigen::MatrixXd(d_ff.asDiagonal()) + p_dff;
  const Eigen::MatrixXd q_filter = a.ldlt().solve(psi.transpose() * h * psi + p_dff);      // (5.35)
  const Eigen::MatrixXd l_filter = a.ldlt().solve(psi.transpose() * sg.transpose() * we);  // (5.36)
  Eigen::VectorXd e_stacked(2 * n);
  e_stacked << e_j.row(0).transpose(), e_j.row(1).transpose();
  const Eigen::VectorXd theta_next = q_filter * theta_j + l_filter * e_stacked;  // (5.34)
  for (int q = 0; q < p; ++q) {
    EXPECT_NEAR(update->theta[q], theta_next[q], 1e-7 * theta_next.cwiseAbs().maxCoeff()) << q;
  }
  // (5.38), left-hand side: sigma_max(Q - L SG Psi).
  const Eigen::MatrixXd iteration = q_filter - l_filter * sg * psi;
  const double sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(iteration).singularValues()[0];
  EXPECT_NEAR(update->convergence_value, sigma, 1e-6 * sigma);
  EXPECT_GT(sigma, 0.0);
  // (5.31): the predicted error.
  const Eigen::VectorXd predicted = e_stacked - sg * psi * (theta_next - theta_j);
  for (int k = 0; k < n; ++k) {
    EXPECT_NEAR(update->predicted_error(0, k), predicted[k], 1e-9);
    EXPECT_NEAR(update->predicted_error(1, k), predicted[n + k], 1e-9);
  }
}

TEST(BasisUpdate, UnexcitedParametersKeepTheirValue) {
  TwoAxisCase c;
  // A zero reference on output 1: its basis functions are zero (as R_z in M 5.5).
  c.basis.psi[1].setZero();
  const std::vector<ParameterIndex> parameters = Parameterization(Structure::kFull, 2, 4);
  Weights w{Eigen::Vector2d::Ones(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), {}, {}};
  const Eigen::VectorXd theta_j = Eigen::VectorXd::Constant(16, 0.25);
  Eigen::MatrixXd e_j = Eigen::MatrixXd::Constant(2, c.n, 1e-3);
  auto update = UpdateParameters(parameters, c.basis, c.model, w, theta_j, e_j, {});
  ASSERT_TRUE(update.ok());
  EXPECT_EQ(update->rank, 8);
  for (int q = 0; q < 16; ++q) {
    if (parameters[q].output == 1) {
      EXPECT_EQ(update->theta[q], 0.25) << q;
    }
  }
}

TEST(BasisUpdate, ActuatorLimitsHold) {
  TwoAxisCase c;
  const std::vector<ParameterIndex> parameters = Parameterization(Structure::kDiagonal, 2, 4);
  Weights w{Eigen::Vector2d::Ones(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), {}, {}};
  const Eigen::VectorXd theta_j = Eigen::VectorXd::Zero(8);
  Eigen::MatrixXd e_j(2, c.n);
  for (int k = 0; k < c.n; ++k) e_j.col(k) << 1e-2 * std::sin(0.1 * k), 1e-2 * std::cos(0.05 * k);
  auto free = UpdateParameters(parameters, c.basis, c.model, w, theta_j, e_j, {});
  ASSERT_TRUE(free.ok());
  const Eigen::VectorXd peak = free->feedforward.cwiseAbs().rowwise().maxCoeff();
  BasisUpdateOptions options;
  options.max_abs_input = 0.5 * peak;
  auto limited = UpdateParameters(parameters, c.basis, c.model, w, theta_j, e_j, options);
  ASSERT_TRUE(limited.ok());
  ASSERT_TRUE(limited->summary.IsSolutionUsable()) << limited->summary.FullReport();
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(limited->feedforward.row(i).cwiseAbs().maxCoeff(), 0.5 * peak[i] * (1 + 1e-6));
  }
  // The limited update cannot predict a smaller error than the free (optimal) one.
  EXPECT_GE(limited->predicted_error.squaredNorm(),
            free->predicted_error.squaredNorm() * (1 - 1e-9));
  // Loose limits: the constrained QP finds the closed-form update.
  options.max_abs_input = 10.0 * peak;
  auto loose = UpdateParameters(parameters, c.basis, c.model, w, theta_j, e_j, options);
  ASSERT_TRUE(loose.ok());
  EXPECT_LT((loose->feedforward - free->feedforward).cwiseAbs().maxCoeff(), 1e-4 * peak.maxCoeff());
}

TEST(LiftedUpdate, MatchesTheDenseNormOptimalSolution) {
  const std::vector<ProcessSensitivity> model = {Axis(2.0, true), Axis(0.2, true)};
  const int n = 240;
  Weights w{
      Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(1e-9, 0.0), Eigen::Vector2d(1e-8, 5e-8), {}, {}};
  Eigen::MatrixXd f_j(2, n), e_j(2, n);
  for (int k = 0; k < n; ++k) {
    f_j.col(k) << 0.1 * std::sin(0.05 * k), -0.02 * std::cos(0.03 * k);
    e_j.col(k) << 1e-4 * std::sin(0.11 * k), 2e-5 * std::cos(0.13 * k);
  }
  auto update = UpdateLifted(model, w, f_j, e_j, 1e-13);
  ASSERT_TRUE(update.ok()) << update.status().ToString();
  // The default cut (1e-8 of the peak) drops J'J entries below 1e-8 of its diagonal.
  auto coarse = UpdateLifted(model, w, f_j, e_j, kDefaultBandTolerance);
  ASSERT_TRUE(coarse.ok());
  EXPECT_LT(coarse->bandwidth[0], update->bandwidth[0]);
  EXPECT_LT((coarse->feedforward - update->feedforward).cwiseAbs().maxCoeff(),
            1e-5 * update->feedforward.cwiseAbs().maxCoeff());
  for (int i = 0; i < 2; ++i) {
    const Eigen::MatrixXd j = Lifted(model[i], n);
    const Eigen::MatrixXd m =
        w.error[i] * j.transpose() * j +
        (w.feedforward[i] + w.feedforward_change[i]) * Eigen::MatrixXd::Identity(n, n);
    const Eigen::VectorXd f = f_j.row(i).transpose(), e = e_j.row(i).transpose();
    const Eigen::VectorXd expected =
        m.llt().solve((w.error[i] * j.transpose() * j +
                       w.feedforward_change[i] * Eigen::MatrixXd::Identity(n, n)) *
                          f +
                      w.error[i] * j.transpose() * e);
    const double scale = expected.cwiseAbs().maxCoeff();
    EXPECT_LT((update->feedforward.row(i).transpose() - expected).cwiseAbs().maxCoeff(),
              1e-6 * scale)
        << "axis " << i;
    const Eigen::VectorXd predicted = e - j * (expected - f);
    EXPECT_LT((update->predicted_error.row(i).transpose() - predicted).cwiseAbs().maxCoeff(),
              1e-6 * e.cwiseAbs().maxCoeff());
  }
  // sigma_max(M^-1 W_dff) over both axes, by dense eigenvalues.
  double expected_value = 0.0;
  for (int i = 0; i < 2; ++i) {
    const Eigen::MatrixXd j = Lifted(model[i], n);
    const Eigen::MatrixXd m =
        w.error[i] * j.transpose() * j +
        (w.feedforward[i] + w.feedforward_change[i]) * Eigen::MatrixXd::Identity(n, n);
    const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues()[0];
    expected_value = std::max(expected_value, w.feedforward_change[i] / lambda_min);
  }
  EXPECT_NEAR(update->convergence_value, expected_value, 1e-3 * expected_value);
  // Axis 1 has W_ff = 0: the last input sample reaches no error (h[0] = 0) and is never learnt,
  // so M^-1 W_dff has the eigenvalue 1 there.
  EXPECT_NEAR(update->convergence_value, 1.0, 1e-12);
}

TEST(LiftedUpdate, ActuatorLimitsHoldAtTheBoxConstrainedOptimum) {
  const std::vector<ProcessSensitivity> model = {Axis(2.0, true)};
  const int n = 300;
  Weights w{Eigen::VectorXd::Ones(1),
            Eigen::VectorXd::Zero(1),
            Eigen::VectorXd::Constant(1, 1e-8),
            {},
            {}};
  const Eigen::MatrixXd f_j = Eigen::MatrixXd::Zero(1, n);
  Eigen::MatrixXd e_j(1, n);
  for (int k = 0; k < n; ++k) e_j(0, k) = 1e-3 * std::sin(0.05 * k) * std::exp(-0.01 * k);
  auto free = UpdateLifted(model, w, f_j, e_j, 1e-13);
  ASSERT_TRUE(free.ok());
  const double limit = 0.5 * free->feedforward.cwiseAbs().maxCoeff();
  LiftedOptions options;
  options.max_abs_input = Eigen::VectorXd::Constant(1, limit);
  auto limited = UpdateLifted(model, w, f_j, e_j, 1e-13, options);
  ASSERT_TRUE(limited.ok()) << limited.status().ToString();
  ASSERT_TRUE(limited->constrained);
  ASSERT_TRUE(limited->summary.IsSolutionUsable()) << limited->summary.FullReport();
  const Eigen::VectorXd f = limited->feedforward.row(0).transpose();
  EXPECT_LE(f.cwiseAbs().maxCoeff(), limit * (1 + 1e-6));
  // KKT of min 1/2 f'M f - r'f, |f| <= limit, with the dense M: the gradient vanishes where f is
  // inside, and pushes outwards where f sits on a bound.
  const Eigen::MatrixXd j = Lifted(model[0], n);
  const Eigen::MatrixXd m = j.transpose() * j + 1e-8 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd r = j.transpose() * e_j.row(0).transpose();
  const Eigen::VectorXd g = m * f - r;
  const double tol = 1e-4 * r.cwiseAbs().maxCoeff();
  int active = 0;
  for (int k = 0; k < n; ++k) {
    if (f[k] > limit * (1 - 1e-4)) {
      EXPECT_LE(g[k], tol) << k;
      ++active;
    } else if (f[k] < -limit * (1 - 1e-4)) {
      EXPECT_GE(g[k], -tol) << k;
      ++active;
    } else {
      EXPECT_NEAR(g[k], 0.0, tol) << k;
    }
  }
  EXPECT_GT(active, 0);
}

TEST(LiftedUpdate, NeedsARegularisingWeight) {
  const std::vector<ProcessSensitivity> model = {Axis(1.0, true)};
  Weights w{Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1), {}, {}};
  auto update =
      UpdateLifted(model, w, Eigen::MatrixXd::Zero(1, 50), Eigen::MatrixXd::Ones(1, 50), 1e-13);
  ASSERT_FALSE(update.ok());
  EXPECT_EQ(update.status().field(), "weights");
}

// Out of line: GCC 12 warns falsely (-Wrestrict) on inlined copies of one-character strings.
[[gnu::noinline]] void AddName(google::protobuf::RepeatedPtrField<std::string>* names,
                               const char* name) {
  names->Add()->assign(name);
}

v1::IlcRequest ValidRequest() {
  v1::IlcRequest r;
  r.set_sample_time_s(kTs);
  AddName(r.mutable_output_names(), "y");
  AddName(r.mutable_input_names(), "Fy");
  AddName(r.mutable_output_units(), "m");
  AddName(r.mutable_input_units(), "N");
  r.mutable_reference()->set_orders(2);
  r.mutable_reference()->set_samples(20);
  for (int k = 0; k < 20; ++k) {
    r.mutable_reference()->add_data(1e-3 * k * k);
    r.mutable_reference()->add_data(2e-3 * k / kTs);
  }
  r.add_basis("velocity");
  r.add_basis("acceleration");
  r.mutable_model()->add_axes()->set_mass(2.0);
  r.mutable_error()->set_rows(1);
  r.mutable_error()->set_cols(20);
  for (int k = 0; k < 20; ++k) r.mutable_error()->add_data(1e-5 * k);
  return r;
}

TEST(IlcDesign, NamesParametersWithPhysicalUnits) {
  v1::IlcResult result;
  ASSERT_TRUE(Design(ValidRequest(), &result).ok());
  ASSERT_EQ(result.parameters_size(), 2);
  EXPECT_EQ(result.parameters(1).name(), "acceleration[Fy<-y]");
  EXPECT_EQ(result.parameters(1).unit(), "N s^2/m");
  EXPECT_EQ(result.parameters(0).unit(), "N s/m");
  EXPECT_EQ(result.feedforward().rows(), 1u);
  EXPECT_EQ(result.feedforward().cols(), 20u);
  EXPECT_EQ(result.basis_functions().rows(), 2u);
  EXPECT_TRUE(result.monotonic());
  EXPECT_TRUE(result.outcome().feasible());
  EXPECT_FALSE(result.outcome().report().empty());
}

TEST(IlcDesign, RejectsBadInputNamingTheField) {
  struct Case {
    std::function<void(v1::IlcRequest*)> edit;
    std::string field;
  };
  const std::vector<Case> cases = {
      {[](v1::IlcRequest* r) { r->set_sample_time_s(-1); }, "sample_time_s"},
      {[](v1::IlcRequest* r) { r->set_structure("triangular"); }, "structure"},
      {[](v1::IlcRequest* r) { r->set_differentiator("forward"); }, "differentiator"},
      {[](v1::IlcRequest* r) { r->add_basis("crackle"); }, "basis[2]"},
      {[](v1::IlcRequest* r) { r->add_basis("velocity"); }, "basis[2]"},
      {[](v1::IlcRequest* r) { r->mutable_reference()->add_data(1.0); }, "reference.data"},
      {[](v1::IlcRequest* r) { r->mutable_reference()->set_data(3, NAN); }, "reference.data[3]"},
      {[](v1::IlcRequest* r) { r->mutable_error()->set_cols(19); }, "error"},
      {[](v1::IlcRequest* r) { r->add_theta(1.0); }, "theta"},
      {[](v1::IlcRequest* r) { r->mutable_model()->mutable_axes(0)->set_mass(0); },
       "model.axes[0].mass"},
      {[](v1::IlcRequest* r) { r->mutable_weights()->add_error(-1); }, "weights.error[0]"},
      {[](v1::IlcRequest* r) { r->mutable_limits()->add_max_abs(0); }, "limits.max_abs[0]"},
      {[](v1::IlcRequest* r) { r->set_mode("dense"); }, "mode"},
      {[](v1::IlcRequest* r) { r->mutable_weights()->add_feedforward_per_basis(1); },
       "weights.feedforward_per_basis"},
      {[](v1::IlcRequest* r) { r->add_basis("snap"); }, "reference.orders"},
      // One dot between the axis and the feedback's own field (WithFieldPrefix adds it).
      {[](v1::IlcRequest* r) {
         r->mutable_model()->mutable_axes(0)->mutable_feedback()->set_gain(NAN);
       },
       "model.axes[0].feedback.gain"},
  };
  for (const Case& c : cases) {
    v1::IlcRequest r = ValidRequest();
    c.edit(&r);
    v1::IlcResult result;
    const Status s = Design(r, &result);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.field;
    EXPECT_EQ(s.field(), c.field) << s.ToString();
  }
}

}  // namespace
}  // namespace servotune::ilc
