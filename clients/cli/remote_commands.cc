// The CLI's remote mode (DESIGN.md §7): requests travel over the DDS bus to servotuned.
//   design <plugin> --request r.json --server [--wait] [--out res.json] [--id id] [--timeout-s s]
//   status [--timeout-s s]
//   watch <id> [--timeout-s s]
//   result <id> [--out res.json] [--wait] [--timeout-s s]
//   cancel <id> [--reason text] [--timeout-s s]
// The DDS domain is $SERVOTUNE_DDS_DOMAIN (default 0), configured by the bundled loopback XML
// unless $CYCLONEDDS_URI or $SERVOTUNE_DDS_CONFIG names another. Exit codes (command_line.h): 0 ok,
// 2 bad input or unknown request, 3 failed / cancelled design, 4 no server or timeout.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "servotune/bus/design_client.h"

namespace servotune::cli {
namespace {

using std::chrono::milliseconds;

// How long a command looks for a server before it gives up with exit code 4.
constexpr double kDefaultDiscoveryS = 10;
// How long `design --wait` and `watch` wait for the end of a request without --timeout-s.
constexpr double kDefaultWaitS = 3600;
// After a server is found, how long its durable status of a request may take to arrive.
constexpr milliseconds kStatusSettle{3000};

StatusOr<double> TimeoutSeconds(const CommandLine& cl, double fallback) {
  if (!cl.Has("timeout-s")) return fallback;
  const std::string text = cl.Value("timeout-s");
  char* end = nullptr;
  const double s = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(s) || s <= 0) {
    return InvalidArgument("--timeout-s", "'" + text + "' is not a positive number of seconds");
  }
  return s;
}

milliseconds Ms(double seconds) { return milliseconds(static_cast<int64_t>(seconds * 1000)); }

// A client connected to a live server (the one serving `plugin` when given).
struct Connection {
  std::unique_ptr<bus::DesignClient> client;
  bus::ServerStatus server;
};

// `track`: a request id whose durable status must be kept from the first sample on (it arrives
// while the client discovers the server).
StatusOr<Connection> Connect(milliseconds discovery, const std::string& plugin = {},
                             const std::string& track = {}) {
  auto client = bus::DesignClient::Open(bus::BusOptions{});
  if (!client.ok()) return client.status();
  if (!track.empty()) (*client)->Track(track);
  auto server = (*client)->WaitForServer(discovery, plugin);
  if (!server.ok()) return server.status();
  return Connection{std::move(*client), std::move(*server)};
}

// Connect (tracking `id`) and wait until some server has said something of request `id`; a request
// no server knows is NOT_FOUND. Used by `watch` and `result`.
StatusOr<Connection> ConnectToKnownRequest(const std::string& id, double timeout_s) {
  auto connection = Connect(Ms(std::min(timeout_s, kDefaultDiscoveryS)), {}, id);
  if (!connection.ok()) return connection.status();
  auto known = connection->client->WaitForAnyStatus(id, kStatusSettle);
  if (!known.ok()) return known.status();
  if (!*known) {
    return NotFound("id", "no request '" + id + "' is known to the servers");
  }
  return connection;
}

// Writes the result of a complete request (WriteResult), or returns the error it ended with.
Status WriteOutcome(const CommandLine& cl, const bus::RequestProgress& p) {
  if (Status st = p.status->error(); !st.ok()) return st;
  return WriteResult(cl, p.result->payload_type, p.result->payload);
}

std::string StatusLine(const bus::DesignStatus& s) {
  std::ostringstream os;
  os << s.request_id << " " << bus::DesignStateName(s.state);
  if (s.state == bus::DesignState::kRunning) {
    if (s.progress >= 0) os << " progress=" << s.progress;
    os << " iteration=" << s.iteration << " objective=" << s.objective;
  }
  if (s.attempt > 1) os << " attempt=" << s.attempt;
  if (!s.message.empty()) os << " message=\"" << s.message << "\"";
  return os.str();
}

// `watch` on a terminal: one line redrawn, "[#########...........]  45%  iter 12  obj 0.031  msg".
std::string ProgressBar(const bus::DesignStatus& s) {
  constexpr int kWidth = 30;
  const double p = s.progress < 0 ? 0 : std::min(1.0, s.progress);
  const int filled = static_cast<int>(std::lround(p * kWidth));
  std::string bar(1, '[');
  bar.append(filled, '#').append(kWidth - filled, '.').append(1, ']');
  char tail[160];
  std::snprintf(tail, sizeof tail, " %3.0f%%  iter %lld  obj %.6g  %-10s", p * 100,
                static_cast<long long>(s.iteration), s.objective, bus::DesignStateName(s.state));
  std::string line = bar;
  line.append(tail).append(" ").append(s.message);
  if (line.size() > 110) line.resize(110);
  return line;
}

}  // namespace

int RunDesignRemote(const std::string& plugin, const CommandLine& cl) {
  auto timeout = TimeoutSeconds(cl, kDefaultWaitS);
  if (!timeout.ok()) return Fail(timeout.status());
  auto json = ReadInputFile(cl.Value("request"), "--request");
  if (!json.ok()) return Fail(json.status());
  auto connection = Connect(Ms(std::min(*timeout, kDefaultDiscoveryS)), plugin);
  if (!connection.ok()) return Fail(connection.status());
  bus::DesignClient& client = *connection->client;
  const bus::PluginDescription* described = connection->server.FindPlugin(plugin);
  if (described == nullptr) {
    std::string names;
    for (const auto& p : connection->server.plugins) names += (names.empty() ? "" : ", ") + p.name;
    return Fail(NotFound("plugin", "server " + connection->server.server_id + " has no plugin '" +
                                       plugin + "' (it has: " + (names.empty() ? "none" : names) +
                                       ")"));
  }
  auto payload = RequestPayload(described->request_type, cl.Value("request"), *json);
  if (!payload.ok()) return Fail(payload.status());

  bus::DesignRequest request;
  request.request_id = cl.Has("id") ? cl.Value("id") : bus::NewRequestId(client.client_id());
  request.client_id = client.client_id();
  request.plugin = plugin;
  request.payload_type = described->request_type;
  request.payload = std::move(*payload);
  if (Status st = client.Submit(request); !st.ok()) return Fail(st);
  std::cerr << "servotune: request " << request.request_id << " sent to "
            << connection->server.server_id << "\n";

  const bool wait = cl.Has("wait") || cl.Has("out");
  int code = 0;
  if (!wait) {
    // Until the server answers accepted or rejected.
    const auto deadline = std::chrono::steady_clock::now() + Ms(*timeout);
    for (;;) {
      const bus::RequestProgress* p = client.Find(request.request_id);
      if (p && p->status) {
        std::cout << StatusLine(*p->status) << "\n";
        code = ExitCode(p->status->error());
        if (code != 0) Fail(p->status->error());
        break;
      }
      const auto left =
          std::chrono::duration_cast<milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        code = Fail({StatusCode::kUnavailable,
                     "the server did not acknowledge request " + request.request_id + " in time"});
        break;
      }
      auto polled = client.Poll(left);
      if (!polled.ok()) return Fail(polled.status());
    }
    // The request stays on the bus (durable) until the server has it: wait for the acknowledgement.
    if (Status st = client.Flush(std::chrono::seconds(10)); !st.ok()) return Fail(st);
    return code;
  }

  auto done = client.Wait(request.request_id, Ms(*timeout));
  if (!done.ok()) return Fail(done.status());
  Status written = WriteOutcome(cl, *done);
  client.Forget(request.request_id);
  return written.ok() ? 0 : Fail(written);
}

int RunStatus(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"timeout-s"}, {});
  if (!cl.ok()) return Fail(cl.status());
  auto timeout = TimeoutSeconds(*cl, kDefaultDiscoveryS);
  if (!timeout.ok()) return Fail(timeout.status());
  auto connection = Connect(Ms(*timeout));
  if (!connection.ok()) return Fail(connection.status());
  // Other servers on the domain show up within a discovery round.
  const auto until = std::chrono::steady_clock::now() + milliseconds(300);
  while (std::chrono::steady_clock::now() < until) {
    if (auto polled = connection->client->Poll(milliseconds(50)); !polled.ok()) {
      return Fail(polled.status());
    }
  }
  const int64_t now = bus::NowUnixMs();
  for (const bus::ServerStatus& s : connection->client->Servers()) {
    std::cout << s.server_id << "  version " << s.version << "  " << s.host << " pid " << s.pid
              << "  up " << (now - s.started_unix_ms) / 1000 << " s\n"
              << "  workers " << s.workers << "  busy " << s.busy << "  queued " << s.queued
              << "  load " << s.load << "  max payload " << s.max_payload_bytes << " B\n";
    std::cout << "  handled:";
    if (s.jobs.empty()) std::cout << " none";
    for (const auto& [state, count] : s.jobs) {
      std::cout << " " << bus::DesignStateName(state) << "=" << count;
    }
    std::cout << "\n  plugins (api " << s.plugin_api_version << "):\n";
    for (const auto& p : s.plugins) {
      std::cout << "    " << p.name << " " << p.version << "  " << p.request_type << " -> "
                << p.result_type << "\n";
    }
  }
  return 0;
}

int RunWatch(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"timeout-s"}, {});
  if (!cl.ok()) return Fail(cl.status());
  if (cl->positional.size() != 1) return Fail(InvalidArgument("id", "name one request id"));
  const std::string id = cl->positional[0];
  auto timeout = TimeoutSeconds(*cl, kDefaultWaitS);
  if (!timeout.ok()) return Fail(timeout.status());
  auto connection = ConnectToKnownRequest(id, *timeout);
  if (!connection.ok()) return Fail(connection.status());
  bus::DesignClient& client = *connection->client;
  const bool tty = isatty(STDOUT_FILENO);
  auto done = client.Wait(id, Ms(*timeout), [&](const bus::DesignStatus& s) {
    if (tty) {
      std::cout << "\r" << ProgressBar(s) << std::flush;
    } else {
      std::cout << StatusLine(s) << std::endl;
    }
  });
  if (tty) std::cout << "\n";
  if (!done.ok()) return Fail(done.status());
  if (Status st = done->status->error(); !st.ok()) return Fail(st);
  return 0;
}

int RunResult(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"timeout-s", "out"}, {"wait"});
  if (!cl.ok()) return Fail(cl.status());
  if (cl->positional.size() != 1) return Fail(InvalidArgument("id", "name one request id"));
  const std::string id = cl->positional[0];
  auto timeout = TimeoutSeconds(*cl, cl->Has("wait") ? kDefaultWaitS : kDefaultDiscoveryS);
  if (!timeout.ok()) return Fail(timeout.status());
  auto connection = ConnectToKnownRequest(id, *timeout);
  if (!connection.ok()) return Fail(connection.status());
  bus::DesignClient& client = *connection->client;
  const bus::RequestProgress* now = client.Find(id);
  if (!now->complete() && !cl->Has("wait") && !IsFinal(now->status->state)) {
    return Fail({StatusCode::kUnavailable, "request '" + id + "' is " +
                                               bus::DesignStateName(now->status->state) +
                                               ", not finished (use --wait or watch)"});
  }
  // A done request's result may follow its status by a moment.
  auto done = client.Wait(id, cl->Has("wait") ? Ms(*timeout) : kStatusSettle);
  if (!done.ok()) return Fail(done.status());
  if (Status st = WriteOutcome(*cl, *done); !st.ok()) return Fail(st);
  return 0;
}

int RunCancel(int argc, char** argv) {
  auto cl = ParseCommandLine(argc, argv, 2, {"timeout-s", "reason"}, {});
  if (!cl.ok()) return Fail(cl.status());
  if (cl->positional.size() != 1) return Fail(InvalidArgument("id", "name one request id"));
  const std::string id = cl->positional[0];
  auto timeout = TimeoutSeconds(*cl, kDefaultDiscoveryS);
  if (!timeout.ok()) return Fail(timeout.status());
  auto connection = Connect(Ms(*timeout), {}, id);
  if (!connection.ok()) return Fail(connection.status());
  bus::DesignClient& client = *connection->client;
  if (Status st = client.Cancel(id, cl->Value("reason")); !st.ok()) return Fail(st);
  auto done = client.Wait(id, Ms(*timeout));
  if (!done.ok()) return Fail(done.status());
  const bus::DesignStatus& s = *done->status;
  if (s.state == bus::DesignState::kCancelled) {
    std::cout << StatusLine(s) << "\n";
    return 0;
  }
  if (s.state == bus::DesignState::kRejected) return Fail(s.error());
  return Fail({StatusCode::kFailed, "request '" + id + "' was not cancelled: it is already " +
                                        bus::DesignStateName(s.state)});
}

}  // namespace servotune::cli
