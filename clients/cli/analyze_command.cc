// TEMPORARY until the analysis plugin lands.
#include "commands.h"

namespace servotune::cli {

int RunAnalyze(int, char**) { return Fail({StatusCode::kInternal, "analyze is not built yet"}); }

}  // namespace servotune::cli
