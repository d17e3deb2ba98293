// servotune: the command-line client (DESIGN.md §7).
#include <cstring>
#include <iostream>

#include "commands.h"
#include "servotune/sdk/memory.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int argc, char** argv);
  const char* help;
};

constexpr Command kCommands[] = {
    {"analyze", servotune::cli::RunAnalyze,
     "analyze --plant P.json --controller C.json [--rga-hz f1,f2] [--out result.json]"},
    {"design", servotune::cli::RunDesign,
     "design <plugin> --request r.json (--local | --server) [--wait] [--out res.json]"},
    {"plugins", servotune::cli::RunPlugins, "plugins   (list the plugins this CLI finds)"},
    {"status", servotune::cli::RunStatus, "status [--timeout-s s]   (the live servers)"},
    {"watch", servotune::cli::RunWatch, "watch <id> [--timeout-s s]"},
    {"result", servotune::cli::RunResult, "result <id> [--out res.json] [--wait] [--timeout-s s]"},
    {"cancel", servotune::cli::RunCancel, "cancel <id> [--reason text] [--timeout-s s]"},
    {"report", servotune::cli::RunReport,
     "report RESULT.json [--request REQ.json] --out report.html [--png DIR] [--plugin P]\n"
     "  servotune report --fleet DIR --out index.html"},
    {"convert", servotune::cli::RunConvert,
     "convert IN --out OUT [--to json|pb|csv|uff|uff58b|mat|mat73] [--var NAME] "
     "[--freq-unit Hz|rad/s]"},
};

int Usage(std::ostream& os, int code) {
  os << "usage: servotune <command> ...\n";
  for (const auto& c : kCommands) os << "  servotune " << c.help << "\n";
  os << "exit codes: 0 ok, 2 bad input, 3 infeasible/failed design, 4 no server / timeout\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  servotune::RetainFreedMemory();  // design --local runs plugins here, as the worker does
  if (argc < 2) return Usage(std::cerr, 2);
  if (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "help")) return Usage(std::cout, 0);
  for (const auto& c : kCommands) {
    if (!std::strcmp(argv[1], c.name)) return c.run(argc, argv);
  }
  std::cerr << "servotune: unknown command '" << argv[1] << "'\n";
  return Usage(std::cerr, 2);
}
