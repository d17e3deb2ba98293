#include "multirate_ff_trials.h"

#include <cmath>
#include <iomanip>
#include <limits>
#include <ostream>

#include "servotune/sdk/real_matrix.h"

namespace servotune::sim {
namespace {

std::string Channel(const google::protobuf::RepeatedPtrField<std::string>& names, int i,
                    const char* fallback) {
  if (i < names.size()) return names[i];
  std::string name = fallback;
  return name.append(std::to_string(i));
}

double Stacked(const std::vector<double>& rms) {
  double sum = 0.0;
  for (double r : rms) sum += r * r;
  return std::sqrt(sum);
}

// u (inputs x K) on the machine's N samples: cut, or held at its last value.
StatusOr<Eigen::MatrixXd> OnMachineGrid(const v1::RealMatrix& m, int samples) {
  auto u = ReadRealMatrix(m, "feedforward");
  if (!u.ok()) return u.status();
  if (u->cols() == 0) return InvalidArgument("feedforward", "is empty");
  Eigen::MatrixXd out(u->rows(), samples);
  for (int k = 0; k < samples; ++k) out.col(k) = u->col(std::min<Eigen::Index>(k, u->cols() - 1));
  return out;
}

}  // namespace

StatusOr<v1::IlcSimPlant> MachinePlant(const v1::MultirateFfRequest& request, bool with_feedback) {
  const bool truth = request.has_true_model() && request.true_model().modes_size() > 0;
  const v1::MultirateFfModel& model = truth ? request.true_model() : request.model();
  if (model.modes_size() == 0)
    return InvalidArgument("model.modes",
                           "servotune-sim simulates modal models: give model.modes "
                           "or true_model.modes");
  if (request.reference().segments_size() > 0)
    return InvalidArgument("reference.segments", "servotune-sim runs moves only");
  v1::IlcSimPlant plant;
  plant.set_description(std::string("multirate_ff request, the ") +
                        (truth ? "true model" : "model"));
  plant.set_sample_time_s(request.sample_time_s());
  const int n = model.modes(0).c_size();
  for (int i = 0; i < n; ++i) {
    plant.add_outputs(Channel(request.output_names(), i, "y"));
    plant.add_inputs(Channel(request.input_names(), i, "u"));
    plant.mutable_update_model()->add_masses(1.0);  // the ILC update model: unused here
  }
  *plant.mutable_output_units() = request.output_units();
  *plant.mutable_input_units() = request.input_units();
  *plant.mutable_modes() = model.modes();
  if (with_feedback) *plant.mutable_feedback() = request.feedback();
  plant.mutable_reference()->set_trial_length_s(request.reference().trial_length_s());
  *plant.mutable_reference()->mutable_moves() = request.reference().moves();
  return plant;
}

StatusOr<v1::MultirateFfSimRun> RunMultirateFf(const v1::MultirateFfRequest& request,
                                               const PluginCall& call, std::ostream* log) {
  std::vector<SimulatedMachine> machines;
  for (bool feedback : {false, true}) {
    if (feedback && request.feedback_size() == 0) break;
    auto plant = MachinePlant(request, feedback);
    if (!plant.ok()) return plant.status();
    auto machine = SimulatedMachine::Create(*plant);
    if (!machine.ok()) return machine.status();
    machines.push_back(*std::move(machine));
  }
  auto bytes = call(request.SerializeAsString());
  if (!bytes.ok()) return bytes.status();
  v1::MultirateFfResult result;
  if (!result.ParseFromString(*bytes))
    return Status(StatusCode::kInternal,
                  "the result is not a valid servotune.v1.MultirateFfResult");
  if (!result.outcome().feasible())
    return Status(StatusCode::kInfeasible, "no design: " + result.outcome().explanation());
  v1::MultirateFfSimRun run;
  run.set_machine(request.has_true_model() && request.true_model().modes_size() > 0 ? "true model"
                                                                                    : "model");
  run.set_feedback(machines.size() > 1);
  *run.mutable_outputs() = machines[0].plant().outputs();
  double best[2] = {std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
  for (int d = 0; d < result.designs_size(); ++d) {
    const v1::MultirateFfDesign& design = result.designs(d);
    v1::MultirateFfSimDesign* out = run.add_designs();
    out->set_name(design.name());
    for (size_t m = 0; m < machines.size(); ++m) {
      auto u = OnMachineGrid(design.feedforward(), machines[m].samples());
      if (!u.ok()) return u.status();
      auto trial = machines[m].Run(*u);
      if (!trial.ok()) return trial.status();
      for (size_t o = 0; o < trial->rms_continuous.size(); ++o) {
        if (m == 0) {
          out->add_rms_continuous(trial->rms_continuous[o]);
          out->add_rms_on_sample(trial->rms_on_sample[o]);
        } else {
          out->add_rms_continuous_feedback(trial->rms_continuous[o]);
          out->add_rms_on_sample_feedback(trial->rms_on_sample[o]);
        }
      }
      const double total = Stacked(trial->rms_continuous);
      if (total < best[m] * (1.0 - 1e-9)) {
        best[m] = total;
        (m == 0 ? run.set_best_open_loop(d) : run.set_best_feedback(d));
      }
    }
    if (log != nullptr) {
      *log << "  " << std::left << std::setw(32) << design.name() << std::right
           << " RMS e(t) w/o FB";
      for (double r : out->rms_continuous()) *log << " " << std::setprecision(5) << r;
      if (run.feedback()) {
        *log << "   with FB";
        for (double r : out->rms_continuous_feedback()) *log << " " << std::setprecision(5) << r;
      }
      *log << "\n";
    }
  }
  return run;
}

}  // namespace servotune::sim
