// Where plugin libraries are looked for when nobody says: the directory the build put them in,
// overridden by the environment variable SERVOTUNE_PLUGIN_DIR.
#pragma once

#include <string>

namespace servotune::plugin {

std::string DefaultPluginDirectory();

}  // namespace servotune::plugin
