// Qos: a value type over dds_qos_t with chainable setters, and the project's named recipes.
//
// Every endpoint of the project gets its QoS from one of the recipes below (explicit QoS at
// every endpoint; dds/README.md lists which topic uses which):
//   StepTraffic(depth)  per-step batches: reliable, volatile, keep-last `depth` per instance.
//                       dds_write never blocks (it is called from listeners, see qos.cc); the
//                       lockstep protocol keeps every writer within a step of its in-loop
//                       readers, so nothing they need leaves the history; a reader outside the
//                       loop that lags by more than `depth` steps loses samples, never the run.
//   Monitor(depth)      tools watching per-step traffic (saic-ctl echo), and the progress:
//                       best-effort, keep-last, so a slow watcher never slows the run down.
//   LateJoiner(depth)   codebooks, phase control, channel settings, results: reliable +
//                       transient-local on both sides and the writer's durability service
//                       history keep-last `depth` per instance: a process that starts (or
//                       restarts) late receives the latest `depth` samples of every instance.
//                       The history lives only as long as the writer (Cyclone has no
//                       durability service process here).
//   Status(lease)       process status: reliable, transient-local, keep-last 1 and automatic
//                       liveliness with `lease`, so a reader learns when a process died
//                       (DDS_LIVELINESS_CHANGED_STATUS) and a late saic-ctl sees everyone.
// Partitions belong on the Publisher/Subscriber QoS only: Cyclone 0.10.2 silently drops them on
// a reader's or writer's QoS (see ../shared/docs/cyclonedds-notes.md).
// dds_qset_* cannot fail (they return void); creating an entity with an inconsistent Qos fails
// there, with the create call named in the Error.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <vector>

namespace saic::dds {

class Qos {
 public:
  Qos();
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;

  // The QoS an entity has now (dds_get_qos).
  static Qos Of(dds_entity_t entity);

  // --- recipes -----------------------------------------------------------------------------
  static constexpr std::int32_t kStepDepth = 64;
  static Qos StepTraffic(std::int32_t depth = kStepDepth);
  static Qos Monitor(std::int32_t depth = 16);
  static Qos LateJoiner(std::int32_t depth = 1);
  static Qos Status(dds_duration_t lease = DDS_SECS(2));
  // Publisher/subscriber QoS naming its partitions.
  static Qos Partitions(const std::vector<std::string>& partitions);

  // --- setters -----------------------------------------------------------------------------
  Qos& Reliable(dds_duration_t max_blocking = DDS_MSECS(100));
  Qos& BestEffort();
  Qos& KeepLast(std::int32_t depth);
  Qos& KeepAll();
  Qos& ResourceLimits(std::int32_t max_samples, std::int32_t max_instances,
                      std::int32_t max_samples_per_instance);
  // Resource limits for a reader, unless it has its own: at most `max_instances` instances of
  // at most its history's depth each (keep-all: kKeepAllPerInstance), so that no flood grows
  // its memory without bound. Every Reader gets them (saic/dds/reader.h).
  static constexpr std::int32_t kReaderInstances = 1024;
  static constexpr std::int32_t kKeepAllPerInstance = 4096;
  Qos& Bounded(std::int32_t max_instances = kReaderInstances);
  Qos& Volatile();
  Qos& TransientLocal();
  // The writer's history for late joiners (keep-last `depth` per instance).
  Qos& DurabilityService(std::int32_t depth, dds_duration_t cleanup_delay = 0);
  Qos& Liveliness(dds_liveliness_kind_t kind, dds_duration_t lease);
  Qos& Deadline(dds_duration_t period);
  Qos& Partition(const std::vector<std::string>& partitions);
  // USER_DATA: opaque bytes that discovery hands to every matched peer (the endpoint's tag, see
  // Writer::WaitForTaggedReader).
  Qos& UserData(const std::string& data);

  // --- getters (for tests and saic-ctl) ------------------------------------------------------
  bool reliable() const;
  dds_durability_kind_t durability() const;
  dds_history_kind_t history_kind() const;
  std::int32_t history_depth() const;
  std::int32_t max_instances() const;             // DDS_LENGTH_UNLIMITED when unset
  std::int32_t max_samples_per_instance() const;  // DDS_LENGTH_UNLIMITED when unset
  std::vector<std::string> partitions() const;
  std::string user_data() const;                        // empty when unset
  static std::string UserDataOf(const dds_qos_t* qos);  // a discovered endpoint's, say

  const dds_qos_t* get() const { return qos_; }

 private:
  explicit Qos(dds_qos_t* adopt) : qos_(adopt) {}
  dds_qos_t* qos_;
};

}  // namespace saic::dds
