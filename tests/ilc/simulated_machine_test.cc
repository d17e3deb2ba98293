// The simulated machine with the ilc method in this process: the single-mass example of M 5.3.4,
// monotonic convergence (5.38) on a plant equal to its update model, the suspended beam of M 5.5
// (20 trials, diagonal vs full structure), the Table 4.1 comparison of M 4.4 (LPFF with model
// parameters vs parameters tuned by the ILC), and Run against an independent scipy integration.
#include "simulated_machine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "ilc.h"
#include "ilc_trials.h"
#include "servotune/sdk/json.h"

namespace servotune::sim {
namespace {

std::string Example(const std::string& name) {
  return std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/" + name;
}

v1::IlcSimPlant ReadPlant(const std::string& name) {
  v1::IlcSimPlant plant;
  const Status s = ReadJsonFile(Example(name), &plant);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return plant;
}

StatusOr<v1::IlcResult> InProcess(const v1::IlcRequest& request) {
  v1::IlcResult result;
  if (Status s = ilc::Design(request, &result); !s.ok()) return s;
  return result;
}

Eigen::MatrixXd Matrix(const v1::RealMatrix& m) {
  Eigen::MatrixXd out(m.rows(), m.cols());
  for (uint32_t r = 0; r < m.rows(); ++r) {
    for (uint32_t c = 0; c < m.cols(); ++c) out(r, c) = m.data(r * m.cols() + c);
  }
  return out;
}

// M 5.3.4: G = 1/(m s^2), m = 1 kg, T_s = 10 ms, open loop, u = m xi^2 r.
TEST(SingleMass, MultirateZohTracksExactlyEveryTwoSamplesAndBeatsBackward) {
  auto machine = SimulatedMachine::Create(ReadPlant("single_mass.json"));
  ASSERT_TRUE(machine.ok()) << machine.status().ToString();
  double rms_continuous[2], rms_on_sample[2];
  for (int d = 0; d < 2; ++d) {
    v1::IlcRequest request = machine->BaseRequest(2);
    request.add_basis("acceleration");
    request.add_theta(1.0);
    request.set_differentiator(d == 0 ? "multirate_zoh" : "backward");
    auto result = InProcess(request);
    ASSERT_TRUE(result.ok()) << result.status().ToString();
    auto trial = machine->Run(Matrix(result->feedforward()));
    ASSERT_TRUE(trial.ok());
    rms_continuous[d] = trial->rms_continuous[0];
    rms_on_sample[d] = trial->rms_on_sample[0];
    if (d == 0) {
      // State compatibility: the whole state, position and velocity, exact at every second
      // sample (peak r' = 0.44 m/s, so 1e-13 is rounding).
      double even = 0.0, odd = 0.0, even_rate = 0.0, odd_rate = 0.0;
      for (int k = 0; k < machine->samples(); ++k) {
        double& e = k % 2 ? odd : even;
        double& rate = k % 2 ? odd_rate : even_rate;
        e = std::max(e, std::abs(trial->error(0, k)));
        rate = std::max(rate, std::abs(trial->rate_error(0, k)));
      }
      EXPECT_LT(even, 1e-13);
      EXPECT_LT(even_rate, 1e-12);
      EXPECT_GT(odd, 1e-8);  // between them the ZOH input cannot follow r
      EXPECT_GT(odd_rate, 1e-6);
      std::printf(
          "single mass, multirate ZOH: max |e[2i]| = %.3g m, |e'[2i]| = %.3g m/s; "
          "max |e[2i+1]| = %.3g m, |e'[2i+1]| = %.3g m/s\n",
          even, even_rate, odd, odd_rate);
    }
  }
  std::printf(
      "single mass: RMS e(t) multirate ZOH %.4g m, backward %.4g m (on-sample %.4g, %.4g)\n",
      rms_continuous[0], rms_continuous[1], rms_on_sample[0], rms_on_sample[1]);
  EXPECT_LT(rms_continuous[0], 0.01 * rms_continuous[1]);
}

// The beam without its flexible mode, and with a move on R_z as well: the plant is then the two
// decoupled rigid bodies 1/(2 s^2), 1/(0.2 s^2) under the same feedback, so the diagonal update
// model SG (ZOH rigid bodies, the same K) equals the simulated plant on the samples, and (5.38)
// speaks of the iteration that actually runs.
v1::IlcSimPlant ExactModelPlant(double w_dff) {
  v1::IlcSimPlant plant = ReadPlant("suspended_beam.json");
  plant.mutable_modes()->RemoveLast();
  v1::IlcSimMove* rz = plant.mutable_reference()->add_moves();
  rz->set_output(1);
  rz->set_start_s(0.5);
  rz->set_duration_s(1.0);
  rz->set_distance(0.005);
  plant.mutable_feedforward()->mutable_weights()->add_feedforward_change(w_dff);
  return plant;
}

v1::IlcSimRun RunExactModel(double w_dff, int trials, std::vector<std::string> basis = {}) {
  auto machine = SimulatedMachine::Create(ExactModelPlant(w_dff));
  EXPECT_TRUE(machine.ok()) << machine.status().ToString();
  TrialOptions options;
  options.trials = trials;
  options.structure = "full";
  options.basis = basis;
  auto run = RunIlcTrials(*machine, options, InProcess, nullptr);
  EXPECT_TRUE(run.ok()) << run.status().ToString();
  return *run;
}

double Distance(const v1::IlcSimTrial& trial, const v1::IlcSimTrial& to) {
  double sum = 0.0;
  for (int p = 0; p < trial.theta_size(); ++p) {
    sum += (trial.theta(p) - to.theta(p)) * (trial.theta(p) - to.theta(p));
  }
  return std::sqrt(sum);
}

double SquaredOnSample(const v1::IlcSimTrial& trial) {
  double sum = 0.0;
  for (double rms : trial.rms_on_sample()) sum += rms * rms;
  return sum;
}

// The update that (5.38) describes: theta_{j+1} - theta_inf = T (theta_j - theta_inf) with
// T = Q - L SG Psi = A^-1 Psi'W_dff Psi (5.37), A = Psi'(SG'W_e SG + W_ff + W_dff)Psi, when the
// measured e_j is exactly the model's (5.30). sigma_max(T) < 1 makes |theta_j - theta_inf|_2
// shrink by at least that factor at every trial. And with W_ff = 0, T is similar to the symmetric
// A^-1/2 Psi'W_dff Psi A^-1/2 = I - A^-1/2 Psi'SG'W_e SG Psi A^-1/2, whose eigenvalues mu lie in
// [0, 1): each component of e_j - e_inf shrinks by mu, and e_inf (the least-squares residual) is
// W_e-orthogonal to range(SG Psi), so |e_j|^2_We = |e_inf|^2 + |e_j - e_inf|^2 decreases strictly
// (this part needs only rho(T) < 1, which always holds, not (5.38)).
double SquaredContinuous(const v1::IlcSimTrial& trial) {
  double sum = 0.0;
  for (double rms : trial.rms_continuous()) sum += rms * rms;
  return sum;
}

TEST(ExactModel, ParametersAndErrorDecreaseAtEveryTrialWhenTheConvergenceValueIsBelowOne) {
  // Velocity and acceleration bases, full structure (8 parameters), W_e = 1, W_ff = 0,
  // W_dff = 1e-6: (5.38) = 0.498, so learning takes many trials.
  const std::vector<std::string> basis = {"velocity", "acceleration"};
  const int trials = 10;
  // theta_inf, the fixed point: with W_dff = 0 one update from any trial lands on it.
  const v1::IlcSimTrial theta_inf = RunExactModel(0.0, 1, basis).trials(1);
  const v1::IlcSimRun run = RunExactModel(1e-6, trials, basis);
  const double sigma = run.convergence_value();
  std::printf("exact model, W_dff = 1e-6: (5.38) = %.4g\n", sigma);
  EXPECT_GT(sigma, 0.3);
  EXPECT_LT(sigma, 0.8);
  for (int j = 0; j <= trials; ++j) {
    const v1::IlcSimTrial& t = run.trials(j);
    std::printf(
        "  trial %2d: |theta_j - theta_inf| %.4e, |e_j|^2 on-sample %.6e, RMS e(t) %.4e m "
        "%.4e rad\n",
        j, Distance(t, theta_inf), SquaredOnSample(t), t.rms_continuous(0), t.rms_continuous(1));
  }
  for (int j = 1; j <= trials; ++j) {
    SCOPED_TRACE(j);
    const v1::IlcSimTrial& now = run.trials(j);
    const v1::IlcSimTrial& before = run.trials(j - 1);
    // (5.38): the parameter error contracts by at least sigma (1e-6: rounding of theta_inf).
    EXPECT_LE(Distance(now, theta_inf), sigma * Distance(before, theta_inf) * (1.0 + 1e-6));
    // The W_e-weighted on-sample error, strictly (W_e = 1 on both outputs: the stacked sum).
    EXPECT_LT(SquaredOnSample(now), SquaredOnSample(before));
    // Not guaranteed (between samples) but holds here: the stacked continuous-time error (R_z
    // alone sits on its intersample ZOH floor, 8.2514e-10 rad, from trial 4 on).
    EXPECT_LT(SquaredContinuous(now), SquaredContinuous(before));
  }
  // Still learning at the end: not a one-step settle.
  EXPECT_GT(Distance(run.trials(trials), theta_inf), 1e-5 * Distance(run.trials(0), theta_inf));
}

// The plugin's first update (full structure, four bases, change weight w_dff) after a trial
// without feedforward on `plant`.
StatusOr<v1::IlcResult> FirstUpdateWithChangeWeight(const v1::IlcSimPlant& plant, double w_dff) {
  auto machine = SimulatedMachine::Create(plant);
  if (!machine.ok()) return machine.status();
  v1::IlcRequest request = machine->BaseRequest(4);
  request.set_structure("full");
  for (const char* b : {"position", "velocity", "acceleration", "snap"}) request.add_basis(b);
  request.mutable_weights()->add_feedforward_change(w_dff);
  auto trial = machine->Run(Eigen::MatrixXd::Zero(2, machine->samples()));
  if (!trial.ok()) return trial.status();
  request.mutable_error()->set_rows(2);
  request.mutable_error()->set_cols(static_cast<uint32_t>(machine->samples()));
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < machine->samples(); ++k)
      request.mutable_error()->add_data(trial->error(o, k));
  }
  return InProcess(request);
}

TEST(ExactModel, WarnsAndLosesTheParameterGuaranteeWhenTheConvergenceValueIsAboveOne) {
  // Position, velocity, acceleration, snap (16 parameters), W_dff = 1e-7: the raw-coordinate
  // T is far from normal, (5.38) = sigma_max(T) >> 1 although rho(T) < 1.
  const v1::IlcSimTrial theta_inf = RunExactModel(0.0, 1).trials(1);
  const v1::IlcSimRun run = RunExactModel(1e-7, 4);
  std::printf("exact model, W_dff = 1e-7: (5.38) = %.4g; |theta_j - theta_inf| %.4g -> %.4g\n",
              run.convergence_value(), Distance(run.trials(0), theta_inf),
              Distance(run.trials(1), theta_inf));
  EXPECT_GT(run.convergence_value(), 1.0);
  // Without (5.38) the parameter error may grow, and does at trial 1 ...
  EXPECT_GT(Distance(run.trials(1), theta_inf), Distance(run.trials(0), theta_inf));
  // ... while the weighted error still falls (it needs only rho(T) < 1, see above).
  for (int j = 1; j <= 4; ++j) {
    EXPECT_LT(SquaredOnSample(run.trials(j)), SquaredOnSample(run.trials(j - 1)));
  }
  // The plugin says so.
  auto result = FirstUpdateWithChangeWeight(ExactModelPlant(1e-7), 1e-7);
  ASSERT_TRUE(result.ok());
  EXPECT_NEAR(result->convergence_value(), run.convergence_value(), 1e-9 * run.convergence_value());
  EXPECT_FALSE(result->monotonic());
  bool warned = false;
  for (const std::string& w : result->warnings()) warned |= w.find("(5.38)") != std::string::npos;
  EXPECT_TRUE(warned);
}

struct BeamRuns {
  v1::IlcSimRun diagonal, full;
};

BeamRuns RunBeam(const v1::IlcSimPlant& plant) {
  auto machine = SimulatedMachine::Create(plant);
  EXPECT_TRUE(machine.ok()) << machine.status().ToString();
  BeamRuns runs;
  for (const char* structure : {"diagonal", "full"}) {
    TrialOptions options;
    options.trials = 20;
    options.structure = structure;
    auto run = RunIlcTrials(*machine, options, InProcess, nullptr);
    EXPECT_TRUE(run.ok()) << run.status().ToString();
    (std::string(structure) == "full" ? runs.full : runs.diagonal) = *run;
  }
  return runs;
}

// M 5.5: 20 trials with the diagonal rigid-body update model.
TEST(SuspendedBeam, FullStructureCompensatesTheInteraction) {
  const BeamRuns runs = RunBeam(ReadPlant("suspended_beam.json"));
  ASSERT_EQ(runs.full.trials_size(), 21);
  const v1::IlcSimTrial& d = runs.diagonal.trials(20);
  const v1::IlcSimTrial& f = runs.full.trials(20);
  std::printf(
      "beam after 20 trials: RMS e(t) y %.4g / %.4g m, Rz %.4g / %.4g rad (diagonal / full), "
      "Rz ratio %.1f; (5.38) %.3g / %.3g\n",
      d.rms_continuous(0), f.rms_continuous(0), d.rms_continuous(1), f.rms_continuous(1),
      d.rms_continuous(1) / f.rms_continuous(1), runs.diagonal.convergence_value(),
      runs.full.convergence_value());
  EXPECT_GE(d.rms_continuous(1) / f.rms_continuous(1), 10.0);
  EXPECT_LE(f.rms_continuous(0), d.rms_continuous(0));
  // Learning worked at all: y from the feedback-only trial 0 down by orders of magnitude.
  EXPECT_LT(f.rms_continuous(0), 1e-3 * runs.full.trials(0).rms_continuous(0));
  // W_dff = 0: (5.38) = 0, and for the update model one update would reach the fixed point.
  // The plant is not the model, so trials 1..20 still move a little; that they do so without
  // any rise is observed here, not guaranteed (see ConvergesWithout... below and ExactModel.*).
  for (const v1::IlcSimRun* run : {&runs.diagonal, &runs.full}) {
    EXPECT_EQ(run->convergence_value(), 0.0);
    EXPECT_TRUE(run->monotonic_rms()) << run->structure();
  }
}

v1::IlcSimRun BeamWithChangeWeight(double w_dff) {
  v1::IlcSimPlant plant = ReadPlant("suspended_beam.json");
  plant.mutable_feedforward()->mutable_weights()->add_feedforward_change(w_dff);
  auto machine = SimulatedMachine::Create(plant);
  EXPECT_TRUE(machine.ok());
  TrialOptions options;
  options.trials = 20;
  options.structure = "full";
  auto run = RunIlcTrials(*machine, options, InProcess, nullptr);
  EXPECT_TRUE(run.ok()) << run.status().ToString();
  std::printf(
      "beam, full, W_dff = %g: (5.38) = %.4g, RMS e(t) Rz trial 1 %.4g, trial 20 %.4g, "
      "monotonic per output %d, stacked %d\n",
      w_dff, run->convergence_value(), run->trials(1).rms_continuous(1),
      run->trials(20).rms_continuous(1), run->monotonic_rms(), run->monotonic_total());
  return *run;
}

// (5.38) < 1 guarantees monotonic convergence of the iteration (5.37) of the update model, when
// the measured error is the model's (ExactModel.* above). The beam is not its update model: the
// flexible mode and the coupling through it are missing from the diagonal rigid-body SG, so the
// iteration that runs is theta_{j+1} = Q theta_j + L e_j with e_j from the real plant, whose
// matrix Q - L (SG)_plant Psi (5.37) is not the one (5.38) bounds. Here, W_dff = 1e-8, (5.38) =
// 0.197 and R_z's RMS does rise once (0.22 %, trial 2 -> 3), as nothing forbids. What holds and
// is asserted: (5.38) itself, convergence of theta to a fixed point, and the overall decrease.
TEST(SuspendedBeam, ConvergesWithoutAMonotonicityGuaranteeForTheMismatchedPlant) {
  const v1::IlcSimRun run = BeamWithChangeWeight(1e-8);
  EXPECT_GT(run.convergence_value(), 0.1);
  EXPECT_LT(run.convergence_value(), 0.3);
  double worst_rise = 0.0;
  int worst_at = 0;
  for (int j = 1; j < run.trials_size(); ++j) {
    for (int o = 0; o < 2; ++o) {
      const double rise = run.trials(j).rms_continuous(o) / run.trials(j - 1).rms_continuous(o);
      if (rise - 1.0 > worst_rise) worst_rise = rise - 1.0, worst_at = j;
    }
  }
  const double first_step = Distance(run.trials(1), run.trials(0));
  const double last_step = Distance(run.trials(20), run.trials(19));
  std::printf(
      "beam, full, W_dff = 1e-8: largest rise of an output's RMS e(t) %.3g %% (into trial %d; "
      "not asserted); |theta_20 - theta_19| / |theta_1 - theta_0| = %.3g\n",
      100 * worst_rise, worst_at, last_step / first_step);
  // theta settles (the plant's iteration contracts, if more slowly than (5.38) says) ...
  EXPECT_LT(last_step, 1e-6 * first_step);
  // ... and learning helped: both outputs far below the feedback-only trial 0, R_z below trial 1.
  for (int o = 0; o < 2; ++o) {
    EXPECT_LT(run.trials(20).rms_continuous(o), 0.1 * run.trials(0).rms_continuous(o)) << o;
  }
  EXPECT_LT(run.trials(20).rms_continuous(1), run.trials(1).rms_continuous(1));
}

TEST(SuspendedBeam, WarnsWhenTheConvergenceValueIsAboveOne) {
  const v1::IlcSimRun run = BeamWithChangeWeight(1e-7);
  EXPECT_GE(run.convergence_value(), 1.0);
  auto result = FirstUpdateWithChangeWeight(ReadPlant("suspended_beam.json"), 1e-7);
  ASSERT_TRUE(result.ok());
  EXPECT_FALSE(result->monotonic());
  bool warned = false;
  for (const std::string& w : result->warnings()) warned |= w.find("(5.38)") != std::string::npos;
  EXPECT_TRUE(warned);
}

// M 4.4 Table 4.1: LPFF with the model parameters (trial 0) and with parameters tuned by the ILC
// (min |e[k]|_2 with the exact discrete model, 5 trials), the degree-7 move of 4 pi rad in 0.15 s.
// Expected values: tests/ilc/table41_reference.py (numpy/scipy, independent of this code), which
// also gives MRFF (exact state tracking of the ZOH plant every 2 / 4 samples) as the bound.
struct Table41Case {
  const char* file;
  double model_rms, tuned_rms, mrff_rms;  // rad, the scipy script
  std::vector<double> tuned_theta;        // argmin |e[k]|_2, the scipy script
  double thesis_model_rms, thesis_tuned_rms;
  bool reproduces_thesis;  // G2 does (the reference was identified from it), G4 does not (README)
};

TEST(Table41, TunedParametersAgainstAnIndependentSimulationAndTheThesis) {
  const Table41Case cases[] = {
      {"g2_mass_damper_spring.json",
       0.18014101,
       2.2603947e-3,
       1.815e-3,
       {3.99962924, 9.01155394e-2, 3.82972457e-4},
       1.78e-1,
       2.20e-3,
       true},
      {"g4_mass_spring_mass.json",
       5.1799569e-4,
       5.1472731e-4,
       4.394e-4,
       {3.99999602e-4, 1.98871679e-9},
       4.14e-3,
       8.35e-4,
       false},
  };
  for (const Table41Case& c : cases) {
    SCOPED_TRACE(c.file);
    auto machine = SimulatedMachine::Create(ReadPlant(c.file));
    ASSERT_TRUE(machine.ok()) << machine.status().ToString();
    TrialOptions options;
    options.trials = 5;
    options.structure = "diagonal";
    auto run = RunIlcTrials(*machine, options, InProcess, nullptr);
    ASSERT_TRUE(run.ok()) << run.status().ToString();
    const double model = run->trials(0).rms_continuous(0);
    const double tuned = run->trials(5).rms_continuous(0);
    std::printf(
        "Table 4.1 %s: RMS e(t) LPFF model parameters %.4g rad, tuned %.4g rad (thesis "
        "%.3g, %.3g; MRFF %.4g)\n",
        c.file, model, tuned, c.thesis_model_rms, c.thesis_tuned_rms, c.mrff_rms);
    EXPECT_NEAR(model, c.model_rms, 1e-4 * c.model_rms);
    EXPECT_NEAR(tuned, c.tuned_rms, 1e-4 * c.tuned_rms);
    ASSERT_EQ(run->trials(5).theta_size(), static_cast<int>(c.tuned_theta.size()));
    for (size_t p = 0; p < c.tuned_theta.size(); ++p) {
      EXPECT_NEAR(run->trials(5).theta(p), c.tuned_theta[p], 1e-6 * std::abs(c.tuned_theta[p]));
    }
    // W_ff = W_dff = 0 and the exact model: one Gauss-Newton step reaches the fixed point, (5.38) =
    // 0.
    EXPECT_NEAR(run->convergence_value(), 0.0, 1e-12);
    EXPECT_NEAR(run->trials(1).rms_continuous(0), tuned, 1e-9 * tuned);
    EXPECT_LT(tuned, model);
    EXPECT_LT(run->trials(5).rms_on_sample(0), run->trials(0).rms_on_sample(0));
    // Tuned LPFF at the level of MRFF (the thesis's claim), within 25 %.
    EXPECT_LT(tuned, 1.25 * c.mrff_rms);
    if (c.reproduces_thesis) {
      EXPECT_NEAR(model / c.thesis_model_rms, 1.0, 0.05);
      EXPECT_NEAR(tuned / c.thesis_tuned_rms, 1.0, 0.05);
    }
  }
}

// Run against an independent integration: tests/ilc/modal_plant_reference.py gives a 2x2 plant
// with a rigid mode per axis and a flexible 7.3 Hz mode coupling both, PD (+ notch) feedback, a
// move on y and a feedforward sequence; it simulates the ZOH loop with scipy's solve_ivp (DOP853,
// rtol 1e-12) and prints the plant, u_ff, e[k] and the RMS of e(t) on the T_s / 8 grid.
struct PythonReference {
  v1::IlcSimPlant plant;
  Eigen::MatrixXd feedforward, error;
  std::vector<double> rms_continuous, rms_on_sample;
};

std::optional<PythonReference> RunModalPlantReference() {
  const std::string command = "/usr/bin/python3 " + std::string(SERVOTUNE_SOURCE_DIR) +
                              "/tests/ilc/modal_plant_reference.py";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return std::nullopt;
  std::string text;
  char buffer[1 << 16];
  for (size_t got; (got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;)
    text.append(buffer, got);
  if (pclose(pipe) != 0) return std::nullopt;
  PythonReference ref;
  std::vector<std::vector<double>> u, e;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "plant") {
      if (!ParseJson(line.substr(6), &ref.plant).ok()) return std::nullopt;
      continue;
    }
    int row = 0;
    if (key == "u_ff" || key == "e") in >> row;
    std::vector<double> values;
    for (double v; in >> v;) values.push_back(v);
    if (key == "u_ff") u.push_back(values);
    if (key == "e") e.push_back(values);
    if (key == "rms_continuous") ref.rms_continuous = values;
    if (key == "rms_on_sample") ref.rms_on_sample = values;
  }
  if (u.size() != 2 || e.size() != 2 || ref.rms_continuous.size() != 2) return std::nullopt;
  ref.feedforward.resize(2, static_cast<Eigen::Index>(u[0].size()));
  ref.error.resize(2, static_cast<Eigen::Index>(e[0].size()));
  for (int i = 0; i < 2; ++i) {
    if (u[i].size() != u[0].size() || e[i].size() != u[0].size()) return std::nullopt;
    ref.feedforward.row(i) = Eigen::Map<const Eigen::RowVectorXd>(u[i].data(), u[i].size());
    ref.error.row(i) = Eigen::Map<const Eigen::RowVectorXd>(e[i].data(), e[i].size());
  }
  return ref;
}

TEST(SimulatedMachine, RunMatchesAnIndependentIntegrationWithAFlexibleMode) {
  const std::optional<PythonReference> ref = RunModalPlantReference();
  ASSERT_TRUE(ref.has_value()) << "tests/ilc/modal_plant_reference.py failed";
  auto machine = SimulatedMachine::Create(ref->plant);
  ASSERT_TRUE(machine.ok()) << machine.status().ToString();
  ASSERT_EQ(machine->samples(), ref->feedforward.cols());
  auto trial = machine->Run(ref->feedforward);
  ASSERT_TRUE(trial.ok()) << trial.status().ToString();
  const double error_scale = ref->error.cwiseAbs().maxCoeff();
  const double worst = (trial->error - ref->error).cwiseAbs().maxCoeff();
  std::printf(
      "modal plant vs solve_ivp: RMS e(t) %.10g m, %.10g rad, relative differences %.2g, %.2g "
      "(on-sample %.2g, %.2g); max |e[k] - e_ref[k]| = %.3g (of max |e| %.3g)\n",
      trial->rms_continuous[0], trial->rms_continuous[1],
      trial->rms_continuous[0] / ref->rms_continuous[0] - 1.0,
      trial->rms_continuous[1] / ref->rms_continuous[1] - 1.0,
      trial->rms_on_sample[0] / ref->rms_on_sample[0] - 1.0,
      trial->rms_on_sample[1] / ref->rms_on_sample[1] - 1.0, worst, error_scale);
  EXPECT_LT(worst, 1e-9 * error_scale);
  for (int o = 0; o < 2; ++o) {
    EXPECT_NEAR(trial->rms_continuous[o], ref->rms_continuous[o], 1e-9 * ref->rms_continuous[o]);
    EXPECT_NEAR(trial->rms_on_sample[o], ref->rms_on_sample[o], 1e-9 * ref->rms_on_sample[o]);
  }
}

TEST(SimulatedMachine, RejectsABadPlantFileNamingTheField) {
  v1::IlcSimPlant plant = ReadPlant("suspended_beam.json");
  plant.mutable_modes(2)->add_b(1.0);
  auto machine = SimulatedMachine::Create(plant);
  ASSERT_FALSE(machine.ok());
  EXPECT_EQ(machine.status().field(), "modes[2].b");
  plant = ReadPlant("suspended_beam.json");
  plant.mutable_reference()->mutable_moves(0)->set_output(5);
  machine = SimulatedMachine::Create(plant);
  ASSERT_FALSE(machine.ok());
  EXPECT_EQ(machine.status().field(), "reference.moves[0].output");
  struct Case {
    std::function<void(v1::IlcSimPlant*)> edit;
    std::string field, says;  // the field path and a part of the message
  };
  const std::vector<Case> cases = {
      // 0.25 s + 2.3 s ends after the 2.5 s trial.
      {[](v1::IlcSimPlant* p) { p->mutable_reference()->mutable_moves(0)->set_duration_s(2.3); },
       "reference.moves[0].duration_s",
       "ends at 2.5499999999999998 s, after "
       "reference.trial_length_s 2.5 s"},
      {[](v1::IlcSimPlant* p) { p->mutable_reference()->mutable_moves(0)->set_start_s(2.0); },
       "reference.moves[0].duration_s", "the move starting at 2 s ends at 3 s"},
      {[](v1::IlcSimPlant* p) { p->mutable_update_model()->mutable_masses()->RemoveLast(); },
       "update_model.masses", "1 masses for 2 axes"},
      {[](v1::IlcSimPlant* p) { p->mutable_update_model()->set_masses(1, -0.2); },
       "update_model.masses[1]", "-0.20000000000000001 is not positive"},
      {[](v1::IlcSimPlant* p) { p->mutable_update_model()->set_masses(0, NAN); },
       "update_model.masses[0]", "nan is not positive"},
      // Nested fields with one dot: the controller's own field after "feedback[0]".
      {[](v1::IlcSimPlant* p) { p->mutable_feedback(0)->set_derivative_lowpass_hz(100.0); },
       "feedback[0].derivative_lowpass_hz", ""},
      {[](v1::IlcSimPlant* p) { p->mutable_feedback(1)->set_notch_hz(100.0); },
       "feedback[1].notch.", ""},
  };
  for (const Case& c : cases) {
    plant = ReadPlant("suspended_beam.json");
    c.edit(&plant);
    machine = SimulatedMachine::Create(plant);
    ASSERT_FALSE(machine.ok()) << c.field;
    const Status& s = machine.status();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(s.field().substr(0, c.field.size()), c.field) << s.ToString();
    EXPECT_EQ(s.field().find(".."), std::string::npos) << s.ToString();
    EXPECT_NE(s.message().find(c.says), std::string::npos) << s.ToString();
  }
}

}  // namespace
}  // namespace servotune::sim
