// Kept apart from the loader so servotuned, which never dlopens a plugin, links this alone.
#include "servotune/sdk/plugin_directory.h"

#include <cstdlib>

namespace servotune::plugin {

std::string DefaultPluginDirectory() {
  if (const char* env = std::getenv("SERVOTUNE_PLUGIN_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return SERVOTUNE_DEFAULT_PLUGIN_DIR;
}

}  // namespace servotune::plugin
