#include "ilc_trials.h"

#include <algorithm>
#include <iomanip>
#include <ostream>

#include "servotune/sdk/real_matrix.h"

namespace servotune::sim {
namespace {

int Order(const std::string& basis) {
  if (basis == "velocity") return 1;
  if (basis == "acceleration") return 2;
  if (basis == "jerk") return 3;
  if (basis == "snap") return 4;
  return 0;
}

StatusOr<Eigen::MatrixXd> ReadFeedforward(const v1::IlcResult& result, int rows, int cols) {
  const v1::RealMatrix& f = result.feedforward();
  if (static_cast<int>(f.rows()) != rows || static_cast<int>(f.cols()) != cols ||
      f.data_size() != rows * cols) {
    return Status(StatusCode::kInternal, "the plugin returned a feedforward of " +
                                             std::to_string(f.rows()) + " x " +
                                             std::to_string(f.cols()) + ", not " +
                                             std::to_string(rows) + " x " + std::to_string(cols));
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) m(r, c) = f.data(r * cols + c);
  }
  return m;
}

}  // namespace

StatusOr<v1::IlcSimRun> RunIlcTrials(const SimulatedMachine& machine, const TrialOptions& options,
                                     const Designer& designer, std::ostream* log) {
  std::vector<std::string> basis = options.basis;
  if (basis.empty()) {
    basis.assign(machine.plant().feedforward().basis().begin(),
                 machine.plant().feedforward().basis().end());
  }
  if (basis.empty()) basis = {"position", "velocity", "acceleration", "snap"};
  int orders = 1;
  for (const std::string& b : basis) orders = std::max(orders, Order(b));

  v1::IlcRequest base = machine.BaseRequest(orders);
  base.set_structure(options.structure);
  base.set_differentiator(options.differentiator);
  base.set_mode(options.mode);
  for (const std::string& b : basis) base.add_basis(b);
  *base.mutable_weights() = machine.plant().feedforward().weights();

  const int ny = machine.outputs(), nu = machine.inputs(), n = machine.samples();
  v1::IlcSimRun run;
  run.set_structure(options.structure);
  run.set_differentiator(options.differentiator);
  run.set_mode(options.mode);
  *run.mutable_outputs() = machine.plant().outputs();
  *run.mutable_output_units() = machine.plant().output_units();
  run.set_sample_time_s(machine.plant().sample_time_s());

  std::vector<double> theta(machine.plant().feedforward().initial_theta().begin(),
                            machine.plant().feedforward().initial_theta().end());
  Eigen::MatrixXd feedforward = Eigen::MatrixXd::Zero(nu, n);
  if (options.mode == "basis") {
    // Trial 0: u_ff = Psi theta_0, evaluated by the plugin (a request without an error).
    v1::IlcRequest request = base;
    for (double v : theta) request.add_theta(v);
    auto result = designer(request);
    if (!result.ok()) return result.status();
    for (const v1::IlcParameter& p : result->parameters()) run.add_parameter_names(p.name());
    theta.assign(result->theta().begin(), result->theta().end());
    auto f = ReadFeedforward(*result, nu, n);
    if (!f.ok()) return f.status();
    feedforward = *f;
  }
  bool monotonic = true, monotonic_total = true;
  for (int j = 0; j <= options.trials; ++j) {
    auto outcome = machine.Run(feedforward);
    if (!outcome.ok()) return outcome.status();
    if (j == 0) WriteRealMatrix(outcome->error, run.mutable_first_trial_error());
    if (j == options.trials) WriteRealMatrix(outcome->error, run.mutable_last_trial_error());
    v1::IlcSimTrial* trial = run.add_trials();
    trial->set_trial(static_cast<uint32_t>(j));
    for (int o = 0; o < ny; ++o) {
      trial->add_rms_continuous(outcome->rms_continuous[o]);
      trial->add_rms_on_sample(outcome->rms_on_sample[o]);
    }
    for (double v : theta) trial->add_theta(v);
    if (j > 0) {
      const v1::IlcSimTrial& previous = run.trials(j - 1);
      for (int o = 0; o < ny; ++o) {
        if (trial->rms_continuous(o) > previous.rms_continuous(o) * (1.0 + 1e-6)) monotonic = false;
      }
      double total = 0.0, previous_total = 0.0;
      for (int o = 0; o < ny; ++o) {
        total += trial->rms_continuous(o) * trial->rms_continuous(o);
        previous_total += previous.rms_continuous(o) * previous.rms_continuous(o);
      }
      if (total > previous_total * (1.0 + 2e-6)) monotonic_total = false;
    }
    if (log != nullptr) {
      *log << "trial " << std::setw(3) << j << "  rms e(t)";
      for (int o = 0; o < ny; ++o) {
        *log << "  " << machine.plant().outputs(o) << " " << std::scientific << std::setprecision(4)
             << outcome->rms_continuous[o];
      }
      *log << "   on-sample";
      for (int o = 0; o < ny; ++o) *log << "  " << outcome->rms_on_sample[o];
      *log << std::defaultfloat << "\n";
    }
    if (j == options.trials) break;

    v1::IlcRequest request = base;
    for (double v : theta) request.add_theta(v);
    WriteRealMatrix(outcome->error, request.mutable_error());
    if (options.mode == "lifted") WriteRealMatrix(feedforward, request.mutable_feedforward());
    auto result = designer(request);
    if (!result.ok()) return result.status();
    theta.assign(result->theta().begin(), result->theta().end());
    auto f = ReadFeedforward(*result, nu, n);
    if (!f.ok()) return f.status();
    feedforward = *f;
    run.set_convergence_value(result->convergence_value());
    if (log != nullptr) {
      for (const std::string& w : result->warnings()) {
        if (j == 0) *log << "  plugin warning: " << w << "\n";
      }
    }
  }
  run.set_monotonic_rms(monotonic);
  run.set_monotonic_total(monotonic_total);
  return run;
}

}  // namespace servotune::sim
