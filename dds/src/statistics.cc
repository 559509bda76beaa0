#include "saic/dds/statistics.h"

#include <dds/dds.h>
#include <dds/ddsc/dds_statistics.h>

#include <algorithm>
#include <vector>

#include "saic/dds/error.h"

namespace saic::dds {
namespace {

void Collect(dds_entity_t entity, WriterTotals& t) {
  // Readers and writers both have statistics; only writers have rexmit_bytes.
  if (dds_statistics* s = dds_create_statistics(entity); s != nullptr) {
    if (const dds_stat_keyvalue* kv = dds_lookup_statistic(s, "rexmit_bytes"); kv != nullptr) {
      ++t.writers;
      t.rexmit_bytes += kv->u.u64;
      if (const dds_stat_keyvalue* th = dds_lookup_statistic(s, "throttle_count"); th != nullptr)
        t.throttle_count += th->u.u32;
    }
    dds_delete_statistics(s);
  }
  const dds_return_t n = dds_get_children(entity, nullptr, 0);
  if (n <= 0) return;  // no children, or an entity that has none (a reader's conditions: fine)
  std::vector<dds_entity_t> children(static_cast<std::size_t>(n));
  const dds_return_t got = Check(dds_get_children(entity, children.data(), children.size()),
                                 "dds_get_children", "statistics walk");
  children.resize(std::min(children.size(), static_cast<std::size_t>(got)));
  for (dds_entity_t c : children) Collect(c, t);
}

}  // namespace

WriterTotals SumWriterStatistics(const Entity& entity) {
  WriterTotals t;
  Collect(entity.handle(), t);
  return t;
}

std::string Describe(const WriterTotals& t) {
  return "retransmitted " + std::to_string(t.rexmit_bytes) + " bytes (" +
         std::to_string(t.writers) + " writers, throttled " + std::to_string(t.throttle_count) +
         " times)";
}

}  // namespace saic::dds
