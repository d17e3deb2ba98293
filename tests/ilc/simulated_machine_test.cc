// The simulated machine with the ilc method in this process: the single-mass example of M 5.3.4,
// the suspended beam of M 5.5 (20 trials, diagonal vs full structure) and the Table 4.1
// comparison of M 4.4 (LPFF with model parameters vs parameters tuned by the ILC).
#include "simulated_machine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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
      // State compatibility: position (and velocity) exact at every second sample.
      double even = 0.0, odd = 0.0;
      for (int k = 0; k < machine->samples(); ++k) {
        (k % 2 ? odd : even) = std::max(k % 2 ? odd : even, std::abs(trial->error(0, k)));
      }
      EXPECT_LT(even, 1e-13);
      EXPECT_GT(odd, 1e-8);  // between them the ZOH input cannot follow r
      std::printf("single mass, multirate ZOH: max |e[2i]| = %.3g m, max |e[2i+1]| = %.3g m\n",
                  even, odd);
    }
  }
  std::printf(
      "single mass: RMS e(t) multirate ZOH %.4g m, backward %.4g m (on-sample %.4g, %.4g)\n",
      rms_continuous[0], rms_continuous[1], rms_on_sample[0], rms_on_sample[1]);
  EXPECT_LT(rms_continuous[0], 0.01 * rms_continuous[1]);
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
  for (const v1::IlcSimRun* run : {&runs.diagonal, &runs.full}) {
    EXPECT_LT(run->convergence_value(), 1.0);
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

TEST(SuspendedBeam, MonotonicWhenTheConvergenceValueIsBelowOne) {
  // W_dff > 0 makes (5.38) non-zero (slower, more robust learning).
  const v1::IlcSimRun small = BeamWithChangeWeight(1e-9);
  EXPECT_GT(small.convergence_value(), 0.0);
  EXPECT_LT(small.convergence_value(), 1.0);
  EXPECT_TRUE(small.monotonic_rms());
  EXPECT_TRUE(small.monotonic_total());
  // Larger: still < 1, but near the fixed point R_z rises by 0.2 % (trial 2 -> 3): the diagonal
  // model misses the coupling, so its fixed point is not the true optimum, and (5.38) speaks of
  // the model. The rise stays far below the learnt reduction.
  const v1::IlcSimRun larger = BeamWithChangeWeight(1e-8);
  EXPECT_LT(larger.convergence_value(), 1.0);
  double worst_rise = 0.0;
  for (int j = 1; j < larger.trials_size(); ++j) {
    for (int o = 0; o < 2; ++o) {
      worst_rise = std::max(
          worst_rise,
          larger.trials(j).rms_continuous(o) / larger.trials(j - 1).rms_continuous(o) - 1.0);
    }
  }
  std::printf("beam, full, W_dff = 1e-8: largest rise of an output's RMS between trials %.3g %%\n",
              100 * worst_rise);
  EXPECT_LT(worst_rise, 0.01);
  EXPECT_LT(larger.trials(20).rms_continuous(1), larger.trials(1).rms_continuous(1));
}

TEST(SuspendedBeam, WarnsWhenTheConvergenceValueIsAboveOne) {
  const v1::IlcSimRun run = BeamWithChangeWeight(1e-7);
  EXPECT_GE(run.convergence_value(), 1.0);
  v1::IlcSimPlant plant = ReadPlant("suspended_beam.json");
  auto machine = SimulatedMachine::Create(plant);
  ASSERT_TRUE(machine.ok());
  v1::IlcRequest request = machine->BaseRequest(4);
  request.set_structure("full");
  for (const char* b : {"position", "velocity", "acceleration", "snap"}) request.add_basis(b);
  request.mutable_weights()->add_feedforward_change(1e-7);
  auto trial = machine->Run(Eigen::MatrixXd::Zero(2, machine->samples()));
  ASSERT_TRUE(trial.ok());
  request.mutable_error()->set_rows(2);
  request.mutable_error()->set_cols(static_cast<uint32_t>(machine->samples()));
  for (int o = 0; o < 2; ++o) {
    for (int k = 0; k < machine->samples(); ++k)
      request.mutable_error()->add_data(trial->error(o, k));
  }
  auto result = InProcess(request);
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
}

}  // namespace
}  // namespace servotune::sim
