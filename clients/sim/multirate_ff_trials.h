// The multirate feedforward on the simulated machine (issue 19): the plugin designs u[k] for every
// approach of a MultirateFfRequest (in this process or through servotuned, whichever PluginCall
// does), and the machine - the request's true model (else its design model) in modal form,
// simulated exactly between samples - runs each u open loop and, when the request gives feedback
// controllers, with them, reporting the continuous RMS as the ILC trials do (M Table 2.1's
// "w/o FB" and "with FB" columns).
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

#include "servotune/sdk/status.h"
#include "servotune/v1/multirate_ff.pb.h"
#include "simulated_machine.h"

namespace servotune::sim {

// Request bytes to one plugin, result bytes back (plugin_call.h makes them).
using PluginCall = std::function<StatusOr<std::string>(const std::string& payload)>;

// The machine's plant file: modes of the true model (else the model), the request's moves and
// sample time, the feedback when `with_feedback`. Needs modal models and moves only.
StatusOr<v1::IlcSimPlant> MachinePlant(const v1::MultirateFfRequest& request, bool with_feedback);

// `log` (may be null) gets one line per design.
StatusOr<v1::MultirateFfSimRun> RunMultirateFf(const v1::MultirateFfRequest& request,
                                               const PluginCall& call, std::ostream* log);

}  // namespace servotune::sim
