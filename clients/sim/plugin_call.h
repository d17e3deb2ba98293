// One design request to a named plugin as bytes in, bytes out: either the plugin loaded into this
// process (as `servotune design --local`) or a request through servotuned over the DDS bus (as
// `--server`). The multirate-ff command uses it; the owners keep the plugin set or the bus client
// alive as long as the call is used.
#pragma once

#include <memory>
#include <string>

#include "multirate_ff_trials.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/plugin_loader.h"
#include "servotune/sdk/status.h"

namespace servotune::sim {

StatusOr<PluginCall> LocalPluginCall(const std::string& plugin, const std::string& plugin_dir,
                                     std::shared_ptr<plugin::PluginSet>* keep);

StatusOr<PluginCall> ServerPluginCall(const std::string& plugin, double timeout_s,
                                      std::shared_ptr<bus::DesignClient>* keep);

}  // namespace servotune::sim
