// TEMPORARY placeholder until the remote mode (issue 3) lands.
#include "commands.h"

namespace servotune::cli {

int RunDesignRemote(const std::string&, const CommandLine&) {
  return Fail({StatusCode::kUnavailable, "remote mode is not built yet"});
}

}  // namespace servotune::cli
