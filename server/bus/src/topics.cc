#include "servotune/bus/topics.h"

#include <string>

namespace servotune::bus {
namespace {

// --- QoS -----------------------------------------------------------------------------------------
// Every topic: reliable (best-effort loses whole large samples, DESIGN.md §5), keep-last 1 per
// instance (the latest state of a request / machine is what counts), bounded by resource limits.
// Durable topics are transient-local: the writer keeps the last sample of each instance for readers
// that join later; its durability-service history and limits say how much it keeps.
Qos NewKeepLastQos(int32_t max_instances, bool durable) {
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, kMaxBlockingTime);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_resource_limits(qos.get(), max_instances, max_instances, 1);
  if (durable) {
    dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_durability_service(qos.get(), 0, DDS_HISTORY_KEEP_LAST, 1, max_instances,
                                max_instances, 1);
  } else {
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  }
  return qos;
}

// --- field translation ---------------------------------------------------------------------------
char* BorrowText(const std::string& s) { return const_cast<char*>(s.c_str()); }

dds_sequence_octet BorrowBytes(const std::string& s) {
  dds_sequence_octet seq{};
  seq._maximum = seq._length = static_cast<uint32_t>(s.size());
  seq._buffer = reinterpret_cast<uint8_t*>(const_cast<char*>(s.data()));
  seq._release = false;
  return seq;
}

std::string Text(const char* s) { return s ? std::string(s) : std::string(); }

std::string Bytes(const dds_sequence_octet& seq) {
  return seq._buffer ? std::string(reinterpret_cast<const char*>(seq._buffer), seq._length)
                     : std::string();
}

template <typename Seq, typename Element>
Seq BorrowSequence(std::vector<Element>& v) {
  Seq seq{};
  seq._maximum = seq._length = static_cast<uint32_t>(v.size());
  seq._buffer = v.empty() ? nullptr : v.data();
  seq._release = false;
  return seq;
}

servotune_bus_DesignState ToSample(DesignState s) {
  switch (s) {
    case DesignState::kAccepted:
      return servotune_bus_DESIGN_ACCEPTED;
    case DesignState::kRejected:
      return servotune_bus_DESIGN_REJECTED;
    case DesignState::kRunning:
      return servotune_bus_DESIGN_RUNNING;
    case DesignState::kDone:
      return servotune_bus_DESIGN_DONE;
    case DesignState::kFailed:
      return servotune_bus_DESIGN_FAILED;
    case DesignState::kCancelled:
      return servotune_bus_DESIGN_CANCELLED;
  }
  return servotune_bus_DESIGN_FAILED;
}

DesignState FromSample(servotune_bus_DesignState s) {
  switch (s) {
    case servotune_bus_DESIGN_ACCEPTED:
      return DesignState::kAccepted;
    case servotune_bus_DESIGN_REJECTED:
      return DesignState::kRejected;
    case servotune_bus_DESIGN_RUNNING:
      return DesignState::kRunning;
    case servotune_bus_DESIGN_DONE:
      return DesignState::kDone;
    case servotune_bus_DESIGN_FAILED:
      return DesignState::kFailed;
    case servotune_bus_DESIGN_CANCELLED:
      return DesignState::kCancelled;
  }
  return DesignState::kFailed;
}

}  // namespace

// --- DesignRequest -------------------------------------------------------------------------------
Qos TopicTraits<DesignRequest>::NewQos() {
  // Durable so a request written while the server (re)starts still reaches it.
  return NewKeepLastQos(kMaxRequestInstances, true);
}

void TopicTraits<DesignRequest>::Borrow(const DesignRequest& m, Borrowed* out) {
  Sample& s = out->sample;
  s.request_id = BorrowText(m.request_id);
  s.client_id = BorrowText(m.client_id);
  s.plugin = BorrowText(m.plugin);
  s.api_version = m.api_version;
  s.payload_type = BorrowText(m.payload_type);
  s.payload = BorrowBytes(m.payload);
  s.deadline_unix_ms = m.deadline_unix_ms;
  s.priority = m.priority;
  s.machine_id = BorrowText(m.machine_id);
  out->data.clear();
  for (const auto& d : m.data) {
    out->data.push_back({BorrowText(d.topic), BorrowText(d.machine_id), BorrowText(d.channel)});
  }
  s.data = BorrowSequence<dds_sequence_servotune_bus_DataReference>(out->data);
}

void TopicTraits<DesignRequest>::Copy(const Sample& s, DesignRequest* m) {
  m->request_id = Text(s.request_id);
  m->client_id = Text(s.client_id);
  m->plugin = Text(s.plugin);
  m->api_version = s.api_version;
  m->payload_type = Text(s.payload_type);
  m->payload = Bytes(s.payload);
  m->deadline_unix_ms = s.deadline_unix_ms;
  m->priority = s.priority;
  m->machine_id = Text(s.machine_id);
  m->data.clear();
  for (uint32_t i = 0; i < s.data._length; ++i) {
    const auto& d = s.data._buffer[i];
    m->data.push_back({Text(d.topic), Text(d.machine_id), Text(d.channel)});
  }
}

// --- DesignStatus --------------------------------------------------------------------------------
Qos TopicTraits<DesignStatus>::NewQos() {
  // Durable so `servotune watch <id>` started late still sees where the request is.
  return NewKeepLastQos(kMaxRequestInstances, true);
}

void TopicTraits<DesignStatus>::Borrow(const DesignStatus& m, Borrowed* out) {
  Sample& s = out->sample;
  s.request_id = BorrowText(m.request_id);
  s.server_id = BorrowText(m.server_id);
  s.state = ToSample(m.state);
  s.code = m.code;
  s.message = BorrowText(m.message);
  s.field = BorrowText(m.field);
  s.progress = m.progress;
  s.iteration = m.iteration;
  s.objective = m.objective;
  s.attempt = m.attempt;
  s.time_unix_ms = m.time_unix_ms;
}

void TopicTraits<DesignStatus>::Copy(const Sample& s, DesignStatus* m) {
  m->request_id = Text(s.request_id);
  m->server_id = Text(s.server_id);
  m->state = FromSample(s.state);
  m->code = s.code;
  m->message = Text(s.message);
  m->field = Text(s.field);
  m->progress = s.progress;
  m->iteration = s.iteration;
  m->objective = s.objective;
  m->attempt = s.attempt;
  m->time_unix_ms = s.time_unix_ms;
}

// --- DesignResult --------------------------------------------------------------------------------
Qos TopicTraits<DesignResult>::NewQos() {
  // Durable (DESIGN.md §5): a client that reconnects still gets its result.
  return NewKeepLastQos(kMaxRequestInstances, true);
}

void TopicTraits<DesignResult>::Borrow(const DesignResult& m, Borrowed* out) {
  Sample& s = out->sample;
  s.request_id = BorrowText(m.request_id);
  s.server_id = BorrowText(m.server_id);
  s.plugin = BorrowText(m.plugin);
  s.payload_type = BorrowText(m.payload_type);
  s.payload = BorrowBytes(m.payload);
  s.finished_unix_ms = m.finished_unix_ms;
}

void TopicTraits<DesignResult>::Copy(const Sample& s, DesignResult* m) {
  m->request_id = Text(s.request_id);
  m->server_id = Text(s.server_id);
  m->plugin = Text(s.plugin);
  m->payload_type = Text(s.payload_type);
  m->payload = Bytes(s.payload);
  m->finished_unix_ms = s.finished_unix_ms;
}

// --- CancelRequest -------------------------------------------------------------------------------
Qos TopicTraits<CancelRequest>::NewQos() { return NewKeepLastQos(kMaxRequestInstances, true); }

void TopicTraits<CancelRequest>::Borrow(const CancelRequest& m, Borrowed* out) {
  Sample& s = out->sample;
  s.request_id = BorrowText(m.request_id);
  s.client_id = BorrowText(m.client_id);
  s.reason = BorrowText(m.reason);
}

void TopicTraits<CancelRequest>::Copy(const Sample& s, CancelRequest* m) {
  m->request_id = Text(s.request_id);
  m->client_id = Text(s.client_id);
  m->reason = Text(s.reason);
}

// --- ServerStatus --------------------------------------------------------------------------------
Qos TopicTraits<ServerStatus>::NewQos() {
  // Durable so a client learns the servers at once; liveliness so it learns when one is gone.
  Qos qos = NewKeepLastQos(kMaxServerInstances, true);
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, kServerLeaseDuration);
  return qos;
}

void TopicTraits<ServerStatus>::Borrow(const ServerStatus& m, Borrowed* out) {
  Sample& s = out->sample;
  s.server_id = BorrowText(m.server_id);
  s.version = BorrowText(m.version);
  s.api_version = m.api_version;
  s.plugin_api_version = m.plugin_api_version;
  out->plugins.clear();
  for (const auto& p : m.plugins) {
    out->plugins.push_back({BorrowText(p.name), BorrowText(p.version), BorrowText(p.request_type),
                            BorrowText(p.result_type)});
  }
  s.plugins = BorrowSequence<dds_sequence_servotune_bus_PluginDescription>(out->plugins);
  s.workers = m.workers;
  s.busy = m.busy;
  s.queued = m.queued;
  s.load = m.load;
  out->jobs.clear();
  for (const auto& [state, count] : m.jobs) out->jobs.push_back({ToSample(state), count});
  s.jobs = BorrowSequence<dds_sequence_servotune_bus_JobCount>(out->jobs);
  s.max_payload_bytes = m.max_payload_bytes;
  s.started_unix_ms = m.started_unix_ms;
  s.time_unix_ms = m.time_unix_ms;
  s.host = BorrowText(m.host);
  s.pid = m.pid;
}

void TopicTraits<ServerStatus>::Copy(const Sample& s, ServerStatus* m) {
  m->server_id = Text(s.server_id);
  m->version = Text(s.version);
  m->api_version = s.api_version;
  m->plugin_api_version = s.plugin_api_version;
  m->plugins.clear();
  for (uint32_t i = 0; i < s.plugins._length; ++i) {
    const auto& p = s.plugins._buffer[i];
    m->plugins.push_back(
        {Text(p.name), Text(p.version), Text(p.request_type), Text(p.result_type)});
  }
  m->workers = s.workers;
  m->busy = s.busy;
  m->queued = s.queued;
  m->load = s.load;
  m->jobs.clear();
  for (uint32_t i = 0; i < s.jobs._length; ++i) {
    m->jobs.emplace_back(FromSample(s.jobs._buffer[i].state), s.jobs._buffer[i].count);
  }
  m->max_payload_bytes = s.max_payload_bytes;
  m->started_unix_ms = s.started_unix_ms;
  m->time_unix_ms = s.time_unix_ms;
  m->host = Text(s.host);
  m->pid = s.pid;
}

// --- FrfMeasurement, ErrorTrace
// --------------------------------------------------------------------
Qos TopicTraits<FrfMeasurement>::NewQos() { return NewKeepLastQos(kMaxMachineInstances, true); }

void TopicTraits<FrfMeasurement>::Borrow(const FrfMeasurement& m, Borrowed* out) {
  Sample& s = out->sample;
  s.machine_id = BorrowText(m.machine_id);
  s.channel = BorrowText(m.channel);
  s.sequence_number = m.sequence_number;
  s.measured_unix_ms = m.measured_unix_ms;
  s.payload_type = BorrowText(m.payload_type);
  s.payload = BorrowBytes(m.payload);
}

void TopicTraits<FrfMeasurement>::Copy(const Sample& s, FrfMeasurement* m) {
  m->machine_id = Text(s.machine_id);
  m->channel = Text(s.channel);
  m->sequence_number = s.sequence_number;
  m->measured_unix_ms = s.measured_unix_ms;
  m->payload_type = Text(s.payload_type);
  m->payload = Bytes(s.payload);
}

Qos TopicTraits<ErrorTrace>::NewQos() { return NewKeepLastQos(kMaxMachineInstances, true); }

void TopicTraits<ErrorTrace>::Borrow(const ErrorTrace& m, Borrowed* out) {
  Sample& s = out->sample;
  s.machine_id = BorrowText(m.machine_id);
  s.channel = BorrowText(m.channel);
  s.sequence_number = m.sequence_number;
  s.recorded_unix_ms = m.recorded_unix_ms;
  s.sample_time_s = m.sample_time_s;
  s.payload_type = BorrowText(m.payload_type);
  s.payload = BorrowBytes(m.payload);
}

void TopicTraits<ErrorTrace>::Copy(const Sample& s, ErrorTrace* m) {
  m->machine_id = Text(s.machine_id);
  m->channel = Text(s.channel);
  m->sequence_number = s.sequence_number;
  m->recorded_unix_ms = s.recorded_unix_ms;
  m->sample_time_s = s.sample_time_s;
  m->payload_type = Text(s.payload_type);
  m->payload = Bytes(s.payload);
}

}  // namespace servotune::bus
