// `servotune-sim multirate-ff --request r.json [--local | --server] [--out run.json]
//  [--plugin-dir dir] [--timeout-s s]`: every feedforward of a multirate_ff request run on the
// simulated machine, open loop and with the request's feedback (issue 19).
#include "multirate_ff_command.h"

#include <chrono>
#include <cstdlib>
#include <iostream>

#include "command_line.h"
#include "multirate_ff_trials.h"
#include "plugin_call.h"
#include "servotune/sdk/json.h"

namespace servotune::sim {

int RunMultirateFfCommand(int argc, char** argv) {
  auto fail = [](const Status& s) { return cli::Fail(s, "servotune-sim"); };
  auto cl = cli::ParseCommandLine(argc, argv, 2, {"request", "out", "plugin-dir", "timeout-s"},
                                  {"local", "server"});
  if (!cl.ok()) return fail(cl.status());
  if (!cl->positional.empty())
    return fail(InvalidArgument(cl->positional[0], "unexpected argument"));
  if (cl->Has("local") && cl->Has("server"))
    return fail(InvalidArgument("--local/--server", "give at most one of --local and --server"));
  if (!cl->Has("request")) return fail(InvalidArgument("--request", "a request file is needed"));
  v1::MultirateFfRequest request;
  if (Status s = ReadJsonFile(cl->Value("request"), &request); !s.ok()) return fail(s);
  double timeout_s = 60.0;
  if (cl->Has("timeout-s")) {
    timeout_s = std::strtod(cl->Value("timeout-s").c_str(), nullptr);
    if (!(timeout_s > 0)) return fail(InvalidArgument("--timeout-s", "not a positive number"));
  }
  std::shared_ptr<plugin::PluginSet> plugins;
  std::shared_ptr<bus::DesignClient> client;
  const bool server = cl->Has("server");
  StatusOr<PluginCall> call =
      server ? ServerPluginCall("multirate_ff", timeout_s, &client)
             : LocalPluginCall("multirate_ff",
                               cl->Value("plugin-dir", plugin::DefaultPluginDirectory()), &plugins);
  if (!call.ok()) return fail(call.status());
  std::cout << "servotune-sim multirate-ff: " << cl->Value("request") << ", "
            << (server ? "through servotuned" : "local plugin") << "\n";
  auto run = RunMultirateFf(request, *call, &std::cout);
  if (!run.ok()) return fail(run.status());
  std::cout << "machine: the " << run->machine() << ", e(t) on T_s/8; best w/o FB: "
            << run->designs(static_cast<int>(run->best_open_loop())).name();
  if (run->feedback())
    std::cout << ", with FB: " << run->designs(static_cast<int>(run->best_feedback())).name();
  std::cout << "\n";
  if (cl->Has("out")) {
    if (Status s = WriteJsonFile(cl->Value("out"), *run); !s.ok()) return fail(s);
  }
  if (client) client->Flush(std::chrono::seconds(5));
  return 0;
}

}  // namespace servotune::sim
