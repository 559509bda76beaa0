// Cyclone DDS's own counters of an entity's writers (dds_create_statistics; 0.10.2 keeps
// rexmit_bytes and throttle_count per writer): how much the reliable protocol had to send again
// because a reader asked for it (ACKNACK / NACKFRAG). On loopback without loss this stays near 0;
// with loss (Internal/Test/XmitLossiness, a lossy link) it shows the repair at work, and the
// processes log it when a run ends (tests/dds/loss_test.sh reads it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "saic/dds/entity.h"

namespace saic::dds {

struct WriterTotals {
  std::size_t writers = 0;           // writers found under the entity
  std::uint64_t rexmit_bytes = 0;    // bytes retransmitted on request, summed over them
  std::uint64_t throttle_count = 0;  // times a writer waited for its history to drain
};

// Walks every child of `entity` (a participant: its publishers, their writers) and sums the
// writers' statistics.
WriterTotals SumWriterStatistics(const Entity& entity);

// "retransmitted 1234 bytes (9 writers, throttled 0 times)".
std::string Describe(const WriterTotals& t);

}  // namespace saic::dds
