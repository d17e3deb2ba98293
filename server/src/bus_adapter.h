// servotuned's side of the bus: reads DesignRequest and CancelRequest samples and hands them to the
// dispatcher as plain values; publishes DesignStatus, DesignResult and, periodically, ServerStatus.
// Below it nothing knows DDS exists (STYLE.md "Bus code").
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "dispatcher.h"
#include "servotune/bus/messages.h"
#include "servotune/bus/participant.h"

namespace servotune::server {

class BusAdapter : public DesignPublisher {
 public:
  static StatusOr<std::unique_ptr<BusAdapter>> Open(const bus::BusOptions& options);
  ~BusAdapter() override;

  Status PublishStatus(const bus::DesignStatus& status) override;
  Status PublishResult(const bus::DesignResult& result) override;
  void Retire(const std::string& request_id) override;

  uint32_t domain_id() const;
  const std::string& dds_config() const;

  // Serves until `stop` is set: requests and cancels go to `dispatcher`, server_status() is
  // published every `status_period`. Returns an error only when the bus itself fails.
  Status Serve(Dispatcher* dispatcher, const std::function<bus::ServerStatus()>& server_status,
               std::chrono::milliseconds status_period, const std::atomic<bool>& stop);

  // Withdraws the ServerStatus instance (readers see the server gone at once, not after its lease).
  Status Withdraw(const std::string& server_id);

 private:
  BusAdapter() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace servotune::server
