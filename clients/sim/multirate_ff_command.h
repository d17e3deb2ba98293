// The `multirate-ff` command of servotune-sim (multirate_ff_command.cc).
#pragma once

namespace servotune::sim {

int RunMultirateFfCommand(int argc, char** argv);

}  // namespace servotune::sim
