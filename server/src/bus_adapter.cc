#include "bus_adapter.h"

#include "servotune/bus/endpoint.h"
#include "servotune/sdk/clock.h"
#include "servotune/sdk/log.h"

namespace servotune::server {

struct BusAdapter::Impl {
  std::unique_ptr<bus::Participant> participant;  // first: destroyed last
  bus::Topic<bus::DesignRequest> request_topic;
  bus::Topic<bus::DesignStatus> status_topic;
  bus::Topic<bus::DesignResult> result_topic;
  bus::Topic<bus::CancelRequest> cancel_topic;
  bus::Topic<bus::ServerStatus> server_topic;
  bus::Reader<bus::DesignRequest> request_reader;
  bus::Reader<bus::CancelRequest> cancel_reader;
  bus::Writer<bus::DesignStatus> status_writer;
  bus::Writer<bus::DesignResult> result_writer;
  bus::Writer<bus::ServerStatus> server_writer;
  bus::WaitSet waitset;
};

StatusOr<std::unique_ptr<BusAdapter>> BusAdapter::Open(const bus::BusOptions& options) {
  std::unique_ptr<BusAdapter> adapter(new BusAdapter());
  adapter->impl_ = std::make_unique<Impl>();
  Impl& b = *adapter->impl_;
  ASSIGN_OR_RETURN(b.participant, bus::Participant::Open(options));
  const bus::Participant& pp = *b.participant;
  ASSIGN_OR_RETURN(b.request_topic, bus::Topic<bus::DesignRequest>::Create(pp));
  ASSIGN_OR_RETURN(b.status_topic, bus::Topic<bus::DesignStatus>::Create(pp));
  ASSIGN_OR_RETURN(b.result_topic, bus::Topic<bus::DesignResult>::Create(pp));
  ASSIGN_OR_RETURN(b.cancel_topic, bus::Topic<bus::CancelRequest>::Create(pp));
  ASSIGN_OR_RETURN(b.server_topic, bus::Topic<bus::ServerStatus>::Create(pp));
  ASSIGN_OR_RETURN(b.request_reader, bus::Reader<bus::DesignRequest>::Create(pp, b.request_topic));
  ASSIGN_OR_RETURN(b.cancel_reader, bus::Reader<bus::CancelRequest>::Create(pp, b.cancel_topic));
  ASSIGN_OR_RETURN(b.status_writer, bus::Writer<bus::DesignStatus>::Create(pp, b.status_topic));
  ASSIGN_OR_RETURN(b.result_writer, bus::Writer<bus::DesignResult>::Create(pp, b.result_topic));
  ASSIGN_OR_RETURN(b.server_writer, bus::Writer<bus::ServerStatus>::Create(pp, b.server_topic));
  ASSIGN_OR_RETURN(b.waitset, bus::WaitSet::Create(pp));
  for (dds_entity_t c : {b.request_reader.condition(), b.cancel_reader.condition()}) {
    RETURN_IF_ERROR(b.waitset.Attach(c, c));
  }
  return adapter;
}

BusAdapter::~BusAdapter() = default;

uint32_t BusAdapter::domain_id() const { return impl_->participant->domain_id(); }
const std::string& BusAdapter::dds_config() const { return impl_->participant->config(); }

Status BusAdapter::PublishStatus(const bus::DesignStatus& status) {
  return impl_->status_writer.Write(status);
}

Status BusAdapter::PublishResult(const bus::DesignResult& result) {
  return impl_->result_writer.Write(result);
}

void BusAdapter::Retire(const std::string& request_id) {
  bus::DesignStatus status_key;
  status_key.request_id = request_id;
  bus::DesignResult result_key;
  result_key.request_id = request_id;
  Status a = impl_->status_writer.Unregister(status_key);
  Status b = impl_->result_writer.Unregister(result_key);
  if (!a.ok() || !b.ok()) {
    log::Warn("retire_failed",
              {{"request_id", request_id}, {"error", (a.ok() ? b : a).ToString()}});
  }
}

Status BusAdapter::Withdraw(const std::string& server_id) {
  bus::ServerStatus key;
  key.server_id = server_id;
  return impl_->server_writer.Unregister(key);
}

Status BusAdapter::Serve(Dispatcher* dispatcher,
                         const std::function<bus::ServerStatus()>& server_status,
                         std::chrono::milliseconds status_period, const std::atomic<bool>& stop) {
  Impl& b = *impl_;
  // Signals cannot wake a DDS waitset: wake at least this often to look at `stop`.
  constexpr auto kStopCheck = std::chrono::milliseconds(100);
  auto next_status = Clock::now();
  while (!stop.load()) {
    if (Clock::now() >= next_status) {
      if (Status st = b.server_writer.Write(server_status()); !st.ok()) {
        log::Error("publish_server_status_failed", {{"error", st.ToString()}});
      }
      next_status = Clock::now() + status_period;
    }
    const auto wait = std::min<Clock::duration>(kStopCheck, next_status - Clock::now());
    RETURN_IF_ERROR(b.waitset.Wait(wait).status());
    for (;;) {
      ASSIGN_OR_RETURN(auto requests, b.request_reader.Take());
      ASSIGN_OR_RETURN(auto cancels, b.cancel_reader.Take());
      if (requests.empty() && cancels.empty()) break;
      for (auto& r : requests) {
        // Invalid samples only say a client withdrew its request (done with it): nothing to do.
        if (!r.info.valid_data) continue;
        dispatcher->Submit(r.message, r.info.source_unix_ms);
      }
      for (auto& c : cancels) {
        if (c.info.valid_data) dispatcher->Cancel(c.message);
      }
    }
  }
  return Status::Ok();
}

}  // namespace servotune::server
