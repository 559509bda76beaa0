#include "saic/dds/entity.h"

#include <spdlog/spdlog.h>

#include <map>
#include <mutex>
#include <utility>

#include "saic/dds/config.h"
#include "saic/dds/error.h"

namespace saic::dds {

// --- Entity --------------------------------------------------------------------------------

Entity::Entity(dds_entity_t handle, std::string description)
    : handle_(handle), description_(std::move(description)) {}

Entity::Entity(Entity&& other) noexcept
    : handle_(std::exchange(other.handle_, 0)), description_(std::move(other.description_)) {}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Close();
    handle_ = std::exchange(other.handle_, 0);
    description_ = std::move(other.description_);
  }
  return *this;
}

Entity::~Entity() { Close(); }

void Entity::Close() {
  if (handle_ <= 0) return;
  const dds_return_t rc = dds_delete(handle_);
  // Already deleted with its parent: that is how Cyclone works, not an error.
  if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED && rc != DDS_RETCODE_BAD_PARAMETER)
    spdlog::warn("dds_delete failed on {}: {} (code {})", description_, dds_strretcode(rc), rc);
  handle_ = 0;
}

// --- domains -------------------------------------------------------------------------------

namespace {

// The domains this process created, shared by all Participants on them.
struct DomainRegistry {
  struct Domain {
    dds_entity_t handle = 0;
    std::string config;
    int participants = 0;
  };
  std::mutex mu;
  std::map<dds_domainid_t, Domain> domains;
};

DomainRegistry& Domains() {
  static DomainRegistry registry;
  return registry;
}

std::string DomainText(dds_domainid_t domain) { return "domain " + std::to_string(domain); }

void AcquireDomain(dds_domainid_t domain, const std::string& config) {
  DomainRegistry& r = Domains();
  std::lock_guard lock(r.mu);
  auto it = r.domains.find(domain);
  if (it != r.domains.end()) {
    if (it->second.config != config)
      throw Error("dds_create_domain", DDS_RETCODE_PRECONDITION_NOT_MET,
                  DomainText(domain) + " (already created in this process with another config)");
    ++it->second.participants;
    return;
  }
  // PRECONDITION_NOT_MET here means someone created the domain behind the library's back,
  // possibly with Cyclone's defaults: refuse rather than join it.
  const dds_entity_t handle =
      Check(dds_create_domain(domain, config.c_str()), "dds_create_domain", DomainText(domain));
  r.domains[domain] = {handle, config, 1};
}

void ReleaseDomain(dds_domainid_t domain) {
  DomainRegistry& r = Domains();
  std::lock_guard lock(r.mu);
  auto it = r.domains.find(domain);
  if (it == r.domains.end() || --it->second.participants > 0) return;
  const dds_return_t rc = dds_delete(it->second.handle);
  if (rc < 0 && rc != DDS_RETCODE_ALREADY_DELETED && rc != DDS_RETCODE_BAD_PARAMETER)
    spdlog::warn("dds_delete failed on {}: {} (code {})", DomainText(domain), dds_strretcode(rc),
                 rc);
  r.domains.erase(it);
}

}  // namespace

// --- Participant ---------------------------------------------------------------------------

Participant::Participant(dds_domainid_t domain, const ParticipantOptions& options)
    : Entity(0, "participant on " + DomainText(domain)),
      domain_(domain),
      config_(EffectiveConfig(options.extra_config)) {
  AcquireDomain(domain_, config_);
  owns_domain_ref_ = true;
  const dds_entity_t pp = dds_create_participant(
      domain_, options.qos != nullptr ? options.qos->get() : nullptr, nullptr);
  if (pp < 0) {
    ReleaseDomain(domain_);
    owns_domain_ref_ = false;
    Check(pp, "dds_create_participant", description());
  }
  Adopt(pp);
}

Participant::Participant(Participant&& other) noexcept
    : Entity(std::move(other)),
      domain_(other.domain_),
      config_(std::move(other.config_)),
      owns_domain_ref_(std::exchange(other.owns_domain_ref_, false)) {}

Participant::~Participant() {
  Close();
  if (owns_domain_ref_) ReleaseDomain(domain_);
}

// --- Publisher, Subscriber -----------------------------------------------------------------

std::string PartitionsText(const std::vector<std::string>& partitions) {
  if (partitions.empty()) return "the default partition";
  std::string s = "partition";
  s += partitions.size() > 1 ? "s " : " ";
  for (std::size_t i = 0; i < partitions.size(); ++i) {
    if (i > 0) s += ",";
    s += "'" + partitions[i] + "'";
  }
  return s;
}

Publisher::Publisher(const Participant& participant, const std::vector<std::string>& partitions)
    : Publisher(participant, Qos::Partitions(partitions)) {}

Publisher::Publisher(const Participant& participant, const Qos& qos)
    : Entity(0, "publisher in " + PartitionsText(qos.partitions())) {
  Adopt(Check(dds_create_publisher(participant.handle(), qos.get(), nullptr),
              "dds_create_publisher", description()));
}

Subscriber::Subscriber(const Participant& participant, const std::vector<std::string>& partitions)
    : Subscriber(participant, Qos::Partitions(partitions)) {}

Subscriber::Subscriber(const Participant& participant, const Qos& qos)
    : Entity(0, "subscriber in " + PartitionsText(qos.partitions())) {
  Adopt(Check(dds_create_subscriber(participant.handle(), qos.get(), nullptr),
              "dds_create_subscriber", description()));
}

// --- GuardCondition ------------------------------------------------------------------------

GuardCondition::GuardCondition(const Entity& owner) : Entity(0, "guard condition") {
  Adopt(Check(dds_create_guardcondition(owner.handle()), "dds_create_guardcondition",
              description() + " of " + owner.description()));
}

void GuardCondition::Set(bool triggered) {
  Check(dds_set_guardcondition(handle(), triggered), "dds_set_guardcondition", description());
}

bool GuardCondition::triggered() const {
  bool t = false;
  Check(dds_read_guardcondition(handle(), &t), "dds_read_guardcondition", description());
  return t;
}

}  // namespace saic::dds
