#include "servotune/bus/participant.h"

#include <cstdlib>
#include <map>
#include <mutex>

#include "servotune/bus/dds_status.h"

#ifndef SERVOTUNE_DDS_LOOPBACK_CONFIG
#error "SERVOTUNE_DDS_LOOPBACK_CONFIG must name deploy/cyclonedds-loopback.xml"
#endif

namespace servotune::bus {
namespace {

// dds_create_domain may be called once per domain and process: participants opened with an explicit
// configuration share the domain entity, which is deleted with the last of them.
std::mutex domains_mutex;
std::map<uint32_t, std::weak_ptr<Entity>> domains;

StatusOr<std::shared_ptr<Entity>> AcquireDomain(uint32_t id, const std::string& config) {
  std::lock_guard lock(domains_mutex);
  if (auto existing = domains[id].lock()) return existing;
  const dds_entity_t domain = dds_create_domain(id, config.c_str());
  if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) {
    return std::shared_ptr<Entity>();  // created by someone else in this process: use it as is
  }
  if (domain < 0) return DdsStatus(domain, "dds_create_domain", config);
  auto owner = std::make_shared<Entity>(domain);
  domains[id] = owner;
  return owner;
}

StatusOr<uint32_t> DomainId(int32_t requested) {
  if (requested >= 0) return static_cast<uint32_t>(requested);
  const char* env = std::getenv("SERVOTUNE_DDS_DOMAIN");
  if (env == nullptr || *env == '\0') return 0u;
  char* end = nullptr;
  const long id = std::strtol(env, &end, 10);
  // Cyclone DDS domain ids are 0..230 (the RTPS port mapping runs out above).
  if (*end != '\0' || id < 0 || id > 230) {
    return InvalidArgument("SERVOTUNE_DDS_DOMAIN",
                           std::string("'") + env + "' is not a domain id in 0..230");
  }
  return static_cast<uint32_t>(id);
}

}  // namespace

std::string DefaultDdsConfig() { return SERVOTUNE_DDS_LOOPBACK_CONFIG; }

StatusOr<std::unique_ptr<Participant>> Participant::Open(const BusOptions& options) {
  ASSIGN_OR_RETURN(const uint32_t id, DomainId(options.domain_id));
  std::unique_ptr<Participant> p(new Participant());
  p->domain_id_ = id;

  std::string config = options.dds_config;
  if (config.empty() && std::getenv("CYCLONEDDS_URI") == nullptr) {
    const char* env = std::getenv("SERVOTUNE_DDS_CONFIG");
    config = (env && *env) ? env : DefaultDdsConfig();
  }
  if (!config.empty()) {
    ASSIGN_OR_RETURN(p->domain_, AcquireDomain(id, config));
    p->config_ = config;
  } else {
    p->config_ = "CYCLONEDDS_URI";
  }
  const dds_entity_t participant = dds_create_participant(id, nullptr, nullptr);
  if (participant < 0) {
    return DdsStatus(participant, "dds_create_participant", "domain " + std::to_string(id));
  }
  p->participant_ = Entity(participant);
  return p;
}

Participant::~Participant() {
  participant_.Reset();  // before the domain that holds it
}

}  // namespace servotune::bus
