// A DDS domain participant on the servotune domain, configured for loopback by the bundled
// deploy/cyclonedds-loopback.xml unless told otherwise.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>

#include "servotune/bus/entity.h"
#include "servotune/sdk/status.h"

namespace servotune::bus {

struct BusOptions {
  // < 0: $SERVOTUNE_DDS_DOMAIN if set, else 0. Tests give each run its own domain.
  int32_t domain_id = -1;
  // A Cyclone DDS XML configuration file. Empty: $CYCLONEDDS_URI when set (Cyclone reads it
  // itself), else $SERVOTUNE_DDS_CONFIG, else the bundled loopback configuration
  // (DefaultDdsConfig()).
  std::string dds_config;
};

// The bundled loopback configuration: deploy/cyclonedds-loopback.xml of the source tree.
std::string DefaultDdsConfig();

class Participant {
 public:
  static StatusOr<std::unique_ptr<Participant>> Open(const BusOptions& options);
  ~Participant();

  dds_entity_t get() const { return participant_.get(); }
  uint32_t domain_id() const { return domain_id_; }
  // The configuration it was opened with ("CYCLONEDDS_URI" when Cyclone read the environment).
  const std::string& config() const { return config_; }

 private:
  Participant() = default;
  std::shared_ptr<Entity> domain_;  // shared by every participant of this domain in the process
  Entity participant_;
  uint32_t domain_id_ = 0;
  std::string config_;
};

}  // namespace servotune::bus
