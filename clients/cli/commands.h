// The CLI's commands. Each is `int Run<Name>(int argc, char** argv)` with argv[1] the command name,
// returning the process exit code (command_line.h: ExitCode). main.cc lists them.
#pragma once

namespace servotune::cli {

int RunAnalyze(int argc, char** argv);  // analyze_command.cc
int RunDesign(int argc, char** argv);   // design_command.cc: --local here, --server via remote
int RunPlugins(int argc, char** argv);  // design_command.cc: the plugins found locally
int RunStatus(int argc, char** argv);   // remote_commands.cc: the live servers
int RunWatch(int argc, char** argv);    // remote_commands.cc: follow a request
int RunResult(int argc, char** argv);   // remote_commands.cc: a request's result
int RunCancel(int argc, char** argv);   // remote_commands.cc: cancel a request
int RunReport(int argc, char** argv);   // report_command.cc: HTML pages of results
int RunConvert(int argc, char** argv);  // convert_command.cc: FRF files between formats

}  // namespace servotune::cli

#include <optional>
#include <string>

#include "command_line.h"
#include "servotune/v1/common.pb.h"

namespace servotune::cli {

// JSON request file -> protobuf bytes of the named message type (protobuf JSON mapping, proto
// field names kept). Any message type of idl/proto is known to the CLI.
StatusOr<std::string> JsonToPayload(const std::string& message_type, const std::string& json,
                                    const std::string& field = "request");

// The payload of a request file's content: binary protobuf when `path` ends in .pb / .binpb
// (checked to parse as message_type), else JsonToPayload (request_file.cc).
StatusOr<std::string> RequestPayload(const std::string& message_type, const std::string& path,
                                     const std::string& content);

// The whole content of an input file; `field` names the option in the error ("--request").
StatusOr<std::string> ReadInputFile(const std::string& path, const std::string& field);

// A design result: as JSON to --out and then its DesignOutcome's report to stdout (what a person
// reads); without --out the JSON goes to stdout. A result whose outcome is not feasible returns
// kInfeasible (exit 3) after it is written, with the outcome's explanation. The verdict and the
// report are read from the outcome alone (servotune/sdk/design_outcome.h: ReadOutcome).
Status WriteResult(const CommandLine& cl, const std::string& message_type,
                   const std::string& bytes);

// The verdict of a result's outcome: Ok when feasible (or when the result carries no outcome, as
// only a test plugin's echo can), else kInfeasible with "the design is infeasible: <explanation>".
Status DesignVerdict(const std::optional<v1::DesignOutcome>& outcome);

// remote_commands.cc: `design <plugin> --server ...` after design_command.cc parsed the flags.
int RunDesignRemote(const std::string& plugin, const CommandLine& cl);

}  // namespace servotune::cli
