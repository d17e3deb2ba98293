// Learning trials against the `ilc` plugin (issue 8): trial j applies u_ff,j to the simulated
// machine, measures e_j, and asks the plugin (in this process or through servotuned, whichever
// `Designer` does) for theta_{j+1} and u_ff,j+1. Trial 0 uses theta_0 (the plant file's
// initial_theta, or zeros: feedback only), evaluated by the plugin as well, so the simulator does
// no learning maths of its own.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "servotune/sdk/status.h"
#include "servotune/v1/ilc.pb.h"
#include "simulated_machine.h"

namespace servotune::sim {

struct TrialOptions {
  int trials = 20;                               // learning updates; trials 0..trials are run
  std::string structure = "full";                // "full" | "diagonal"
  std::string differentiator = "multirate_zoh";  // "multirate_zoh" | "backward"
  std::string mode = "basis";                    // "basis" | "lifted"
  std::vector<std::string> basis;                // empty: the plant file's, else p, v, a, snap
};

using Designer = std::function<StatusOr<v1::IlcResult>(const v1::IlcRequest&)>;

// Runs the trials; `log` (may be null) gets one line per trial with the RMS errors.
StatusOr<v1::IlcSimRun> RunIlcTrials(const SimulatedMachine& machine, const TrialOptions& options,
                                     const Designer& designer, std::ostream* log);

}  // namespace servotune::sim
