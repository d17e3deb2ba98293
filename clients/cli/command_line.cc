#include "command_line.h"

#include <iostream>

namespace servotune::cli {

std::string CommandLine::Value(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() ? fallback : it->second;
}

StatusOr<CommandLine> ParseCommandLine(int argc, char** argv, int first,
                                       const std::set<std::string>& value_flags,
                                       const std::set<std::string>& switch_flags) {
  CommandLine cl;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      cl.positional.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2);
    std::string value;
    bool has_inline_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_inline_value = true;
    }
    if (value_flags.count(name)) {
      if (!has_inline_value) {
        if (i + 1 >= argc) return InvalidArgument("--" + name, "needs a value");
        value = argv[++i];
      }
      cl.values[name] = value;
    } else if (switch_flags.count(name)) {
      if (has_inline_value) return InvalidArgument("--" + name, "takes no value");
      cl.switches.insert(name);
    } else {
      return InvalidArgument("--" + name, "unknown option");
    }
  }
  return cl;
}

int ExitCode(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 2;
    case StatusCode::kUnavailable:
    case StatusCode::kDeadlineExceeded:
      return 4;
    default:
      return 3;
  }
}

int Fail(const Status& status, const char* program) {
  std::cerr << program << ": " << status.ToString() << "\n";
  return ExitCode(status);
}

}  // namespace servotune::cli
