#include "saic/dds/discovery.h"

#include <thread>

#include "saic/dds/error.h"

namespace saic::dds {
namespace {

void TakeAll(dds_entity_t reader, bool writer, std::vector<EndpointInfo>& out) {
  constexpr int kBatch = 32;
  void* ptrs[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  while (true) {
    const dds_return_t n = Check(dds_take(reader, ptrs, infos, kBatch, kBatch), "dds_take",
                                 writer ? "DCPSPublication reader" : "DCPSSubscription reader");
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(ptrs[i]);
      EndpointInfo info;
      info.writer = writer;
      info.topic = e->topic_name ? e->topic_name : "";
      info.type = e->type_name ? e->type_name : "";
      uint32_t count = 0;
      char** names = nullptr;
      if (e->qos && dds_qget_partition(e->qos, &count, &names)) {
        for (uint32_t k = 0; k < count; ++k) {
          info.partitions.emplace_back(names[k]);
          dds_free(names[k]);
        }
        dds_free(names);
      }
      out.push_back(std::move(info));
    }
    if (n > 0) (void)dds_return_loan(reader, ptrs, n);
    if (n < kBatch) return;
  }
}

}  // namespace

std::vector<EndpointInfo> DiscoverEndpoints(const Participant& participant,
                                            std::chrono::milliseconds wait) {
  const dds_entity_t pubs = Check(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader", "DCPSPublication reader");
  const dds_entity_t subs = Check(
      dds_create_reader(participant.handle(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "dds_create_reader", "DCPSSubscription reader");
  std::this_thread::sleep_for(wait);
  std::vector<EndpointInfo> out;
  TakeAll(pubs, true, out);
  TakeAll(subs, false, out);
  (void)dds_delete(pubs);
  (void)dds_delete(subs);
  return out;
}

}  // namespace saic::dds
