#include "saic/dds/qos.h"

#include <utility>

#include "saic/dds/error.h"

namespace saic::dds {

Qos::Qos() : qos_(dds_create_qos()) {}
Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}
Qos::Qos(const Qos& other) : qos_(dds_create_qos()) {
  Check(dds_copy_qos(qos_, other.qos_), "dds_copy_qos", "a Qos");
}
Qos& Qos::operator=(const Qos& other) {
  if (this != &other) Check(dds_copy_qos(qos_, other.qos_), "dds_copy_qos", "a Qos");
  return *this;
}
Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}
Qos& Qos::operator=(Qos&& other) noexcept {
  std::swap(qos_, other.qos_);
  return *this;
}

Qos Qos::Of(dds_entity_t entity) {
  Qos q;
  Check(dds_get_qos(entity, q.qos_), "dds_get_qos", "entity " + std::to_string(entity));
  return q;
}

Qos Qos::StepTraffic(std::int32_t depth) {
  Qos q;
  // Keep-last, not keep-all: Cyclone never throttles a keep-last writer (a keep-all one blocks
  // once its unacknowledged bytes pass the WHC high-water mark, and the steps are written from
  // listeners on the receive thread, which is the thread that would process the ACKs that
  // unblock it). In lockstep no writer gets more than a step ahead of its in-loop readers, so
  // `depth` samples per instance always hold every sample a reader may still need repaired.
  q.Reliable(DDS_SECS(10)).Volatile().KeepLast(depth);
  return q;
}

Qos Qos::Monitor(std::int32_t depth) {
  Qos q;
  q.BestEffort().Volatile().KeepLast(depth);
  return q;
}

Qos Qos::LateJoiner(std::int32_t depth) {
  Qos q;
  q.Reliable(DDS_SECS(1)).TransientLocal().KeepLast(depth).DurabilityService(depth);
  return q;
}

Qos Qos::Status(dds_duration_t lease) {
  Qos q;
  q.Reliable(DDS_SECS(1))
      .TransientLocal()
      .KeepLast(1)
      .DurabilityService(1)
      .Liveliness(DDS_LIVELINESS_AUTOMATIC, lease);
  return q;
}

Qos Qos::Partitions(const std::vector<std::string>& partitions) {
  Qos q;
  q.Partition(partitions);
  return q;
}

Qos& Qos::Reliable(dds_duration_t max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, max_blocking);
  return *this;
}
Qos& Qos::BestEffort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::KeepLast(std::int32_t depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::KeepAll() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::ResourceLimits(std::int32_t max_samples, std::int32_t max_instances,
                         std::int32_t max_samples_per_instance) {
  dds_qset_resource_limits(qos_, max_samples, max_instances, max_samples_per_instance);
  return *this;
}
Qos& Qos::Bounded(std::int32_t max_instances) {
  std::int32_t samples = DDS_LENGTH_UNLIMITED, instances = DDS_LENGTH_UNLIMITED,
               per_instance = DDS_LENGTH_UNLIMITED;
  if (dds_qget_resource_limits(qos_, &samples, &instances, &per_instance) &&
      (samples != DDS_LENGTH_UNLIMITED || instances != DDS_LENGTH_UNLIMITED ||
       per_instance != DDS_LENGTH_UNLIMITED))
    return *this;  // limits of its own
  per_instance = history_kind() == DDS_HISTORY_KEEP_LAST ? history_depth() : kKeepAllPerInstance;
  return ResourceLimits(max_instances * per_instance, max_instances, per_instance);
}
std::int32_t Qos::max_instances() const {
  std::int32_t samples = DDS_LENGTH_UNLIMITED, instances = DDS_LENGTH_UNLIMITED,
               per_instance = DDS_LENGTH_UNLIMITED;
  (void)dds_qget_resource_limits(qos_, &samples, &instances, &per_instance);
  return instances;
}
std::int32_t Qos::max_samples_per_instance() const {
  std::int32_t samples = DDS_LENGTH_UNLIMITED, instances = DDS_LENGTH_UNLIMITED,
               per_instance = DDS_LENGTH_UNLIMITED;
  (void)dds_qget_resource_limits(qos_, &samples, &instances, &per_instance);
  return per_instance;
}
Qos& Qos::Volatile() {
  dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::TransientLocal() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::DurabilityService(std::int32_t depth, dds_duration_t cleanup_delay) {
  dds_qset_durability_service(qos_, cleanup_delay, DDS_HISTORY_KEEP_LAST, depth,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return *this;
}
Qos& Qos::Liveliness(dds_liveliness_kind_t kind, dds_duration_t lease) {
  dds_qset_liveliness(qos_, kind, lease);
  return *this;
}
Qos& Qos::Deadline(dds_duration_t period) {
  dds_qset_deadline(qos_, period);
  return *this;
}
Qos& Qos::UserData(const std::string& data) {
  dds_qset_userdata(qos_, data.data(), data.size());
  return *this;
}
Qos& Qos::Partition(const std::vector<std::string>& partitions) {
  std::vector<const char*> names;
  names.reserve(partitions.size());
  for (const auto& p : partitions) names.push_back(p.c_str());
  dds_qset_partition(qos_, static_cast<uint32_t>(names.size()), names.data());
  return *this;
}

bool Qos::reliable() const {
  dds_reliability_kind_t kind;
  dds_duration_t blocking;
  return dds_qget_reliability(qos_, &kind, &blocking) && kind == DDS_RELIABILITY_RELIABLE;
}
dds_durability_kind_t Qos::durability() const {
  dds_durability_kind_t kind = DDS_DURABILITY_VOLATILE;
  (void)dds_qget_durability(qos_, &kind);
  return kind;
}
dds_history_kind_t Qos::history_kind() const {
  dds_history_kind_t kind = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  (void)dds_qget_history(qos_, &kind, &depth);
  return kind;
}
std::int32_t Qos::history_depth() const {
  dds_history_kind_t kind = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  (void)dds_qget_history(qos_, &kind, &depth);
  return depth;
}
std::vector<std::string> Qos::partitions() const {
  uint32_t n = 0;
  char** names = nullptr;
  std::vector<std::string> out;
  if (!dds_qget_partition(qos_, &n, &names)) return out;
  for (uint32_t i = 0; i < n; ++i) {
    out.emplace_back(names[i]);
    dds_free(names[i]);
  }
  dds_free(names);
  return out;
}
std::string Qos::user_data() const { return UserDataOf(qos_); }
std::string Qos::UserDataOf(const dds_qos_t* qos) {
  void* value = nullptr;
  size_t size = 0;
  if (qos == nullptr || !dds_qget_userdata(qos, &value, &size)) return {};
  std::string out(static_cast<const char*>(value), size);
  dds_free(value);
  return out;
}

}  // namespace saic::dds
