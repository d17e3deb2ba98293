// Argument parsing for the servotune CLI: `servotune <command> [positional...] [--flag value]
// [--switch]`. Flags are declared per command so a typo is an error, not a silently ignored option.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "servotune/sdk/status.h"

namespace servotune::cli {

struct CommandLine {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // --name value
  std::set<std::string> switches;             // --name

  bool Has(const std::string& name) const { return values.count(name) || switches.count(name); }
  std::string Value(const std::string& name, const std::string& fallback = {}) const;
};

// value_flags take a value, switch_flags do not. Unknown flags are an error naming the flag.
StatusOr<CommandLine> ParseCommandLine(int argc, char** argv, int first,
                                       const std::set<std::string>& value_flags,
                                       const std::set<std::string>& switch_flags);

// DESIGN.md §7: 0 ok, 2 bad input, 3 infeasible/failed design, 4 no server / timeout.
int ExitCode(const Status& status);

// Prints "<program>: <status>" to stderr and returns ExitCode(status).
int Fail(const Status& status, const char* program = "servotune");

}  // namespace servotune::cli
