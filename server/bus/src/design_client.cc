#include "servotune/bus/design_client.h"

#include <unistd.h>

#include <random>
#include <set>
#include <thread>

#include "servotune/bus/endpoint.h"

namespace servotune::bus {
namespace {

std::string HostName() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) return "host";
  return host;
}

using Clock = std::chrono::steady_clock;

}  // namespace

bool RequestProgress::complete() const {
  if (!status || !IsFinal(status->state)) return false;
  return status->state != DesignState::kDone || result.has_value();
}

std::string NewRequestId(const std::string& client_id) {
  std::random_device rd;
  std::mt19937_64 rng((static_cast<uint64_t>(rd()) << 32) ^ rd());
  char suffix[17];
  std::snprintf(suffix, sizeof suffix, "%016llx", static_cast<unsigned long long>(rng()));
  return client_id + "-" + std::to_string(NowUnixMs()) + "-" + suffix;
}

struct DesignClient::Impl {
  std::string client_id;
  // Parent first: destroyed last.
  std::unique_ptr<Participant> participant;
  Topic<DesignRequest> request_topic;
  Topic<DesignStatus> status_topic;
  Topic<DesignResult> result_topic;
  Topic<CancelRequest> cancel_topic;
  Topic<ServerStatus> server_topic;
  Writer<DesignRequest> request_writer;
  Writer<CancelRequest> cancel_writer;
  Reader<DesignStatus> status_reader;
  Reader<DesignResult> result_reader;
  Reader<ServerStatus> server_reader;
  WaitSet waitset;

  std::map<std::string, RequestProgress> tracked;
  std::map<std::string, DesignRequest> submitted;  // key fields, to withdraw the sample
  struct KnownServer {
    ServerStatus status;
    uint64_t writer = 0;
    bool alive = false;
  };
  std::map<std::string, KnownServer> servers;

  Status Open(const BusOptions& options) {
    ASSIGN_OR_RETURN(participant, Participant::Open(options));
    ASSIGN_OR_RETURN(request_topic, Topic<DesignRequest>::Create(*participant));
    ASSIGN_OR_RETURN(status_topic, Topic<DesignStatus>::Create(*participant));
    ASSIGN_OR_RETURN(result_topic, Topic<DesignResult>::Create(*participant));
    ASSIGN_OR_RETURN(cancel_topic, Topic<CancelRequest>::Create(*participant));
    ASSIGN_OR_RETURN(server_topic, Topic<ServerStatus>::Create(*participant));
    ASSIGN_OR_RETURN(request_writer, Writer<DesignRequest>::Create(*participant, request_topic));
    ASSIGN_OR_RETURN(cancel_writer, Writer<CancelRequest>::Create(*participant, cancel_topic));
    ASSIGN_OR_RETURN(status_reader, Reader<DesignStatus>::Create(*participant, status_topic));
    ASSIGN_OR_RETURN(result_reader, Reader<DesignResult>::Create(*participant, result_topic));
    ASSIGN_OR_RETURN(server_reader, Reader<ServerStatus>::Create(*participant, server_topic));
    ASSIGN_OR_RETURN(waitset, WaitSet::Create(*participant));
    for (dds_entity_t c :
         {status_reader.condition(), result_reader.condition(), server_reader.condition()}) {
      RETURN_IF_ERROR(waitset.Attach(c, c));
    }
    return Status::Ok();
  }

  // Takes everything the readers hold; the tracked ids that changed go to `changed`.
  Status Drain(std::set<std::string>* changed) {
    for (;;) {
      ASSIGN_OR_RETURN(auto servers_in, server_reader.Take());
      ASSIGN_OR_RETURN(auto statuses, status_reader.Take());
      ASSIGN_OR_RETURN(auto results, result_reader.Take());
      if (servers_in.empty() && statuses.empty() && results.empty()) return Status::Ok();

      for (auto& s : servers_in) {
        KnownServer& known = servers[s.message.server_id];
        if (s.info.valid_data) {
          known.status = std::move(s.message);
          known.writer = s.info.writer;
        }
        known.alive = s.info.instance_alive;
      }
      for (auto& s : statuses) {
        if (!s.info.valid_data) continue;
        auto it = tracked.find(s.message.request_id);
        if (it == tracked.end()) continue;
        it->second.status = std::move(s.message);
        it->second.statuses_received += 1;
        changed->insert(it->first);
      }
      for (auto& s : results) {
        if (!s.info.valid_data) continue;
        auto it = tracked.find(s.message.request_id);
        if (it == tracked.end()) continue;
        it->second.result = std::move(s.message);
        it->second.results_received += 1;
        changed->insert(it->first);
      }
    }
  }

  StatusOr<std::vector<std::string>> Poll(std::chrono::milliseconds timeout) {
    RETURN_IF_ERROR(waitset.Wait(timeout).status());
    std::set<std::string> changed;
    RETURN_IF_ERROR(Drain(&changed));
    return std::vector<std::string>(changed.begin(), changed.end());
  }

  // The endpoints a request travels through are all matched with some server.
  StatusOr<bool> Matched() const {
    ASSIGN_OR_RETURN(const uint32_t requests, request_writer.MatchedReaders());
    ASSIGN_OR_RETURN(const uint32_t cancels, cancel_writer.MatchedReaders());
    ASSIGN_OR_RETURN(const uint32_t statuses, status_reader.MatchedWriters());
    ASSIGN_OR_RETURN(const uint32_t results, result_reader.MatchedWriters());
    return requests > 0 && cancels > 0 && statuses > 0 && results > 0;
  }
};

StatusOr<std::unique_ptr<DesignClient>> DesignClient::Open(const BusOptions& options,
                                                           std::string client_id) {
  std::unique_ptr<DesignClient> client(new DesignClient());
  client->impl_ = std::make_unique<Impl>();
  client->impl_->client_id =
      client_id.empty() ? HostName() + "-" + std::to_string(getpid()) : std::move(client_id);
  RETURN_IF_ERROR(client->impl_->Open(options));
  return client;
}

DesignClient::~DesignClient() = default;

const std::string& DesignClient::client_id() const { return impl_->client_id; }
uint32_t DesignClient::domain_id() const { return impl_->participant->domain_id(); }

StatusOr<ServerStatus> DesignClient::WaitForServer(std::chrono::milliseconds timeout,
                                                   const std::string& plugin) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    const ServerStatus* any = nullptr;
    const ServerStatus* serving = nullptr;
    for (const auto& [id, s] : impl_->servers) {
      if (!s.alive) continue;
      if (!any) any = &s.status;
      if (!serving && !plugin.empty() && s.status.FindPlugin(plugin)) serving = &s.status;
    }
    const ServerStatus* chosen = serving ? serving : any;
    if (chosen) {
      ASSIGN_OR_RETURN(const bool matched, impl_->Matched());
      if (matched) return *chosen;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) {
      return Status(StatusCode::kUnavailable,
                    chosen ? "a server was seen on DDS domain " + std::to_string(domain_id()) +
                                 " but its endpoints did not match within the timeout"
                           : "no servotuned found on DDS domain " + std::to_string(domain_id()) +
                                 " within " + std::to_string(timeout.count() / 1000.0) + " s");
    }
    // While discovery runs the readers may stay quiet: poll the match state every few ms.
    RETURN_IF_ERROR(Poll(std::min(left, std::chrono::milliseconds(chosen ? 5 : 50))).status());
  }
}

std::vector<ServerStatus> DesignClient::Servers() const {
  std::vector<ServerStatus> out;
  for (const auto& [id, s] : impl_->servers) {
    if (s.alive) out.push_back(s.status);
  }
  return out;
}

void DesignClient::Track(const std::string& request_id) { impl_->tracked[request_id]; }

Status DesignClient::Forget(const std::string& request_id) {
  impl_->tracked.erase(request_id);
  auto it = impl_->submitted.find(request_id);
  if (it == impl_->submitted.end()) return Status::Ok();
  Status st = impl_->request_writer.Unregister(it->second);
  impl_->submitted.erase(it);
  return st;
}

Status DesignClient::Submit(const DesignRequest& request) {
  Track(request.request_id);
  RETURN_IF_ERROR(impl_->request_writer.Write(request));
  DesignRequest key;
  key.request_id = request.request_id;
  impl_->submitted[request.request_id] = std::move(key);
  return Status::Ok();
}

Status DesignClient::Cancel(const std::string& request_id, const std::string& reason) {
  Track(request_id);
  return impl_->cancel_writer.Write({request_id, impl_->client_id, reason});
}

StatusOr<std::vector<std::string>> DesignClient::Poll(std::chrono::milliseconds timeout) {
  return impl_->Poll(timeout);
}

const RequestProgress* DesignClient::Find(const std::string& request_id) const {
  auto it = impl_->tracked.find(request_id);
  return it == impl_->tracked.end() ? nullptr : &it->second;
}

StatusOr<RequestProgress> DesignClient::Wait(
    const std::string& request_id, std::chrono::milliseconds timeout,
    const std::function<void(const DesignStatus&)>& on_status) {
  Track(request_id);
  const auto end = Clock::now() + timeout;
  int seen = 0;
  for (;;) {
    const RequestProgress& p = impl_->tracked[request_id];
    if (on_status && p.status && p.statuses_received != seen) on_status(*p.status);
    seen = p.statuses_received;
    if (p.complete()) return p;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) {
      return Status(StatusCode::kDeadlineExceeded,
                    "no answer for request '" + request_id + "' within " +
                        std::to_string(timeout.count() / 1000.0) + " s (last state: " +
                        (p.status ? DesignStateName(p.status->state) : "none seen") + ")");
    }
    RETURN_IF_ERROR(impl_->Poll(left).status());
  }
}

StatusOr<bool> DesignClient::WaitForAnyStatus(const std::string& request_id,
                                              std::chrono::milliseconds timeout) {
  Track(request_id);
  const auto end = Clock::now() + timeout;
  for (;;) {
    if (impl_->tracked[request_id].status) return true;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
    if (left.count() <= 0) return false;
    RETURN_IF_ERROR(impl_->Poll(left).status());
  }
}

Status DesignClient::Flush(std::chrono::milliseconds timeout) {
  RETURN_IF_ERROR(impl_->request_writer.WaitForAcks(timeout));
  return impl_->cancel_writer.WaitForAcks(timeout);
}

}  // namespace servotune::bus
