// servotune-sim: simulated machine controllers (DESIGN.md §7).
//
//   servotune-sim ilc --plant-file beam.json [--trials 20] [--structure full|diagonal]
//                 [--differentiator multirate_zoh|backward] [--mode basis|lifted]
//                 [--basis position,velocity,acceleration,snap] [--local | --server]
//                 [--out run.json] [--plugin-dir dir] [--timeout-s s]
//
//   servotune-sim multirate-ff --request r.json [--local | --server] [--out run.json]
//
// --local (the default) loads the ilc plugin into this process exactly as `servotune design
// --local` does; --server sends every trial's update to servotuned over the DDS bus and waits for
// its result. Exit codes as the CLI's: 0 ok, 2 bad input, 3 failed update, 4 no server / timeout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "command_line.h"
#include "ilc_trials.h"
#include "multirate_ff_command.h"
#include "servotune/bus/design_client.h"
#include "servotune/sdk/json.h"
#include "servotune/sdk/plugin_loader.h"
#include "simulated_machine.h"

namespace servotune::sim {
namespace {

int Fail(const Status& s) { return cli::Fail(s, "servotune-sim"); }

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ',');) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

StatusOr<v1::IlcResult> ParseResult(const std::string& bytes) {
  v1::IlcResult result;
  if (!result.ParseFromString(bytes)) {
    return Status(StatusCode::kInternal, "the result is not a valid servotune.v1.IlcResult");
  }
  // The verdict from the DesignOutcome alone (what every client judges a design by).
  if (!result.outcome().feasible()) {
    return Status(StatusCode::kInfeasible, "the update failed: " + result.outcome().explanation());
  }
  return result;
}

// The plugin in this process (clients/cli/design_command.cc does the same).
StatusOr<Designer> LocalDesigner(const std::string& plugin_dir,
                                 std::shared_ptr<plugin::PluginSet>* keep) {
  *keep = std::make_shared<plugin::PluginSet>(plugin::LoadPluginDirectory(plugin_dir));
  const plugin::LoadedPlugin* p = (*keep)->Find("ilc");
  if (p == nullptr) {
    return NotFound("--plugin-dir", "no plugin 'ilc' in " + plugin_dir);
  }
  return Designer([p](const v1::IlcRequest& request) -> StatusOr<v1::IlcResult> {
    plugin::RunOutcome outcome = p->Run(request.SerializeAsString());
    if (!outcome.status.ok()) return outcome.status;
    return ParseResult(outcome.result);
  });
}

// Every update through servotuned: submit, wait for the result, forget.
StatusOr<Designer> ServerDesigner(double timeout_s, std::shared_ptr<bus::DesignClient>* keep) {
  auto client = bus::DesignClient::Open(bus::BusOptions{});
  if (!client.ok()) return client.status();
  const auto discovery =
      std::chrono::milliseconds(static_cast<int64_t>(std::min(timeout_s, 10.0) * 1000));
  auto server = (*client)->WaitForServer(discovery, "ilc");
  if (!server.ok()) return server.status();
  const bus::PluginDescription* described = server->FindPlugin("ilc");
  if (described == nullptr) {
    return NotFound("plugin", "server " + server->server_id + " has no plugin 'ilc'");
  }
  *keep = std::shared_ptr<bus::DesignClient>(std::move(*client));
  bus::DesignClient* c = keep->get();
  const std::string payload_type = described->request_type;
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  return Designer([c, payload_type, timeout](const v1::IlcRequest& r) -> StatusOr<v1::IlcResult> {
    bus::DesignRequest request;
    request.request_id = bus::NewRequestId(c->client_id());
    request.client_id = c->client_id();
    request.plugin = "ilc";
    request.payload_type = payload_type;
    request.payload = r.SerializeAsString();
    if (Status s = c->Submit(request); !s.ok()) return s;
    auto done = c->Wait(request.request_id, timeout);
    if (!done.ok()) return done.status();
    c->Forget(request.request_id);
    if (Status s = done->status->error(); !s.ok()) return s;
    return ParseResult(done->result->payload);
  });
}

int RunIlc(int argc, char** argv) {
  auto cl = cli::ParseCommandLine(argc, argv, 2,
                                  {"plant-file", "trials", "structure", "differentiator", "mode",
                                   "basis", "out", "plugin-dir", "timeout-s"},
                                  {"local", "server"});
  if (!cl.ok()) return Fail(cl.status());
  if (!cl->positional.empty()) {
    return Fail(InvalidArgument(cl->positional[0], "unexpected argument"));
  }
  std::map<std::string, std::string>& values = cl->values;
  const std::map<std::string, bool> flags = {{"local", cl->Has("local")},
                                             {"server", cl->Has("server")}};
  if (flags.at("local") && flags.at("server")) {
    return Fail(InvalidArgument("--local/--server", "give at most one of --local and --server"));
  }
  if (!values.count("plant-file"))
    return Fail(InvalidArgument("--plant-file", "a plant file is needed"));
  v1::IlcSimPlant plant;
  if (Status s = ReadJsonFile(values["plant-file"], &plant); !s.ok()) return Fail(s);
  auto machine = SimulatedMachine::Create(plant);
  if (!machine.ok()) {
    // The file goes into the message, the field path stays the plant's own.
    const Status& s = machine.status();
    return Fail(StatusAt(s.code(), s.field(), s.message() + " (in " + values["plant-file"] + ")"));
  }

  TrialOptions options;
  if (values.count("trials")) {
    char* end = nullptr;
    const long t = std::strtol(values["trials"].c_str(), &end, 10);
    if (*end != '\0' || t < 0 || t > 100000) {
      return Fail(InvalidArgument("--trials", "'" + values["trials"] + "' is not a count"));
    }
    options.trials = static_cast<int>(t);
  }
  if (values.count("structure")) options.structure = values["structure"];
  if (values.count("differentiator")) options.differentiator = values["differentiator"];
  if (values.count("mode")) options.mode = values["mode"];
  if (values.count("basis")) options.basis = Split(values["basis"]);
  double timeout_s = 60.0;
  if (values.count("timeout-s")) {
    timeout_s = std::strtod(values["timeout-s"].c_str(), nullptr);
    if (!(timeout_s > 0)) return Fail(InvalidArgument("--timeout-s", "not a positive number"));
  }

  std::shared_ptr<plugin::PluginSet> plugins;
  std::shared_ptr<bus::DesignClient> client;
  StatusOr<Designer> designer =
      flags.at("server")
          ? ServerDesigner(timeout_s, &client)
          : LocalDesigner(values.count("plugin-dir") ? values["plugin-dir"]
                                                     : plugin::DefaultPluginDirectory(),
                          &plugins);
  if (!designer.ok()) return Fail(designer.status());
  std::cout << "servotune-sim ilc: " << values["plant-file"] << ", " << options.structure
            << " structure, " << options.differentiator << " differentiator, " << options.mode
            << " mode, " << (flags.at("server") ? "through servotuned" : "local plugin") << "\n";
  auto run = RunIlcTrials(*machine, options, *designer, &std::cout);
  if (!run.ok()) return Fail(run.status());
  std::cout << "(5.38) of the last update: " << run->convergence_value() << "; continuous RMS "
            << (run->monotonic_rms() ? "non-increasing in every output"
                                     : "NOT monotonic in every output")
            << ", stacked over outputs "
            << (run->monotonic_total() ? "non-increasing" : "NOT monotonic") << "\n";
  if (values.count("out")) {
    if (Status s = WriteJsonFile(values["out"], *run); !s.ok()) return Fail(s);
  }
  if (client) client->Flush(std::chrono::seconds(5));
  return 0;
}

}  // namespace
}  // namespace servotune::sim

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "multirate-ff")
    return servotune::sim::RunMultirateFfCommand(argc, argv);
  if (argc < 2 || std::string(argv[1]) != "ilc") {
    std::cerr << "usage: servotune-sim ilc --plant-file f.json [--trials 20] [--structure "
                 "full|diagonal] [--differentiator multirate_zoh|backward] [--mode basis|lifted] "
                 "[--basis b1,b2,..] [--local|--server] [--out run.json]\n"
                 "       servotune-sim multirate-ff --request r.json [--local|--server] "
                 "[--out run.json]\n";
    return 2;
  }
  return servotune::sim::RunIlc(argc, argv);
}
