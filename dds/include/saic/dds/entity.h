// RAII owners of Cyclone DDS entities: Entity (the common part), Participant, Publisher and
// Subscriber. Topic<T>, Writer<T>, Reader<T> and WaitSet build on Entity in their own headers.
//
// An Entity owns one handle and deletes it (and, as Cyclone does, all its children) when it is
// destroyed or Close()d. Owners are move-only. Children keep their parent's handle only, so
// declare the parent first (members are destroyed in reverse order); deleting a parent first is
// harmless: the child's later dds_delete finds the handle gone and is ignored.
// Each entity carries a description ("writer of topic 'saic_observation'") used in Errors.
#pragma once

#include <dds/dds.h>

#include <string>
#include <vector>

#include "saic/dds/qos.h"

namespace saic::dds {

class Entity {
 public:
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept;
  Entity& operator=(Entity&& other) noexcept;
  ~Entity();

  dds_entity_t handle() const { return handle_; }
  const std::string& description() const { return description_; }
  // Deletes the entity and its children now; idempotent.
  void Close();

 protected:
  Entity(dds_entity_t handle, std::string description);
  void Adopt(dds_entity_t handle) { handle_ = handle; }

 private:
  dds_entity_t handle_ = 0;
  std::string description_;
};

struct ParticipantOptions {
  // XML fragments added after the base configuration (config.h), e.g. tracing for a test.
  std::string extra_config;
  // The participant's own QoS (user data, ...); nullptr for Cyclone's defaults.
  const Qos* qos = nullptr;
};

// A domain participant on `domain`, always with the project's configuration (config.h). The
// domain is created explicitly by the first Participant on it in this process and deleted with
// the last one; every Participant of a domain in one process must ask for the same config.
class Participant : public Entity {
 public:
  explicit Participant(dds_domainid_t domain, const ParticipantOptions& options = {});
  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&&) = delete;
  ~Participant();

  dds_domainid_t domain() const { return domain_; }
  // The configuration string its domain was created with.
  const std::string& config() const { return config_; }

 private:
  dds_domainid_t domain_;
  std::string config_;
  bool owns_domain_ref_ = false;
};

// A publisher; its QoS carries the partitions of every writer created in it.
class Publisher : public Entity {
 public:
  explicit Publisher(const Participant& participant,
                     const std::vector<std::string>& partitions = {});
  Publisher(const Participant& participant, const Qos& qos);
};

// A subscriber; its QoS carries the partitions of every reader created in it.
class Subscriber : public Entity {
 public:
  explicit Subscriber(const Participant& participant,
                      const std::vector<std::string>& partitions = {});
  Subscriber(const Participant& participant, const Qos& qos);
};

// A guard condition: a trigger that a WaitSet can wait on (shutdown, wake-ups between threads).
class GuardCondition : public Entity {
 public:
  explicit GuardCondition(const Entity& owner);
  void Set(bool triggered);
  bool triggered() const;
};

std::string PartitionsText(const std::vector<std::string>& partitions);

}  // namespace saic::dds
