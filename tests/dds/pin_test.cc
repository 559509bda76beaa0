// Writers pinned (saic/dds/pin.h): a guarded reader stores the samples of pinned participants'
// writers only; a foreign participant's samples are dropped before the reader's history (a flood
// of them on the very instance a peer writes does not push the peer's samples out of a keep-last
// history) and counted as foreign_writer. Three participants of one process on one domain of
// its own: the reader's, a peer's and a foreigner's.
#include "saic/dds/pin.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "saic/dds/dds.h"
#include "saic/dds/node.h"
#include "saic/dds/topics.h"

namespace sd = saic::dds;
namespace msg = saic::msg;

namespace {

msg::PhaseSummary Summary(std::uint32_t phase, double value) {
  msg::PhaseSummary s{};
  s.run_id = 5;
  s.phase_index = phase;
  s.visit_tail_fraction = value;
  return s;
}

// Takes everything and returns the values (visit_tail_fraction) of the valid samples, in order.
std::vector<double> TakeValues(sd::Reader<msg::PhaseSummary>& reader) {
  sd::Samples<msg::PhaseSummary> samples(256);
  std::vector<double> out;
  while (reader.Take(samples) > 0)
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (samples.valid(i)) out.push_back(samples[i].visit_tail_fraction);
  return out;
}

TEST(PinnedWriters, AGuardedReaderStoresOnlyThePinnedParticipantsSamples) {
  sd::Participant me(SAIC_DOMAIN_LAYER_PIN);
  sd::Participant peer(SAIC_DOMAIN_LAYER_PIN);
  sd::Participant foreign(SAIC_DOMAIN_LAYER_PIN);
  sd::DropLog drops("test");
  sd::PinnedWriters pins(me, drops);
  EXPECT_TRUE(pins.Pinned(sd::ParticipantGuid(me)));
  EXPECT_FALSE(pins.Pinned(sd::ParticipantGuid(peer)));
  EXPECT_EQ(sd::ToString(sd::ParticipantGuid(me)).size(), 32u);

  // A writer that exists before the reader (matched while the reader is created) and one after.
  auto foreign_topic = sd::MakeTopic<msg::PhaseSummary>(foreign);
  sd::Writer<msg::PhaseSummary> early(foreign, foreign_topic, sd::Qos::LateJoiner(1).KeepLast(1));
  auto peer_topic = sd::MakeTopic<msg::PhaseSummary>(peer);
  sd::Writer<msg::PhaseSummary> early_friend(peer, peer_topic, sd::Qos::LateJoiner(1));
  auto topic = sd::MakeTopic<msg::PhaseSummary>(me);
  pins.Guard(topic, "phase summary");
  // keep-last 2: a flood on the peer's instance would push the peer's samples out, if stored.
  sd::Reader<msg::PhaseSummary> reader(me, topic, sd::Qos::LateJoiner(1).KeepLast(2));
  sd::Writer<msg::PhaseSummary> friendly(peer, peer_topic, sd::Qos::LateJoiner(1).KeepLast(1));
  ASSERT_TRUE(reader.WaitForWriters(3, DDS_SECS(10)));
  // The filter needs the writers' participants before their first sample: the listener has them.
  ASSERT_TRUE(early.WaitForReaders(1, DDS_SECS(10)));
  ASSERT_TRUE(friendly.WaitForReaders(1, DDS_SECS(10)));

  // Nobody pinned but me: both are foreign.
  friendly.Write(Summary(1, 1.0));
  early.Write(Summary(1, 2.0));
  ASSERT_TRUE(friendly.WaitForAcks(DDS_SECS(10)));
  ASSERT_TRUE(early.WaitForAcks(DDS_SECS(10)));
  EXPECT_TRUE(TakeValues(reader).empty());
  EXPECT_EQ(pins.dropped(), 2u);

  // The peer pinned (after its writer matched): its samples are stored, the foreigner's flood on
  // the same instance is not, and leaves the peer's sample where it was.
  pins.Pin(sd::ParticipantGuid(peer));
  friendly.Write(Summary(2, 3.0));
  for (int i = 0; i < 500; ++i) early.Write(Summary(2, 100.0 + i));
  ASSERT_TRUE(early.WaitForAcks(DDS_SECS(10)));
  ASSERT_TRUE(friendly.WaitForAcks(DDS_SECS(10)));
  EXPECT_EQ(TakeValues(reader), std::vector<double>{3.0});
  EXPECT_EQ(pins.dropped(), 502u);
  EXPECT_EQ(drops.total(), 502u);
  EXPECT_NE(drops.Summary().find("foreign_writer 502"), std::string::npos) << drops.Summary();

  // A writer of a pinned participant created later is believed from its first sample; one of
  // the foreigner's is not.
  sd::Writer<msg::PhaseSummary> late_friend(peer, peer_topic, sd::Qos::LateJoiner(1));
  sd::Writer<msg::PhaseSummary> late_foe(foreign, foreign_topic, sd::Qos::LateJoiner(1));
  ASSERT_TRUE(late_friend.WaitForReaders(1, DDS_SECS(10)));
  ASSERT_TRUE(late_foe.WaitForReaders(1, DDS_SECS(10)));
  late_foe.Write(Summary(3, 4.0));
  late_friend.Write(Summary(3, 5.0));
  ASSERT_TRUE(late_foe.WaitForAcks(DDS_SECS(10)));
  ASSERT_TRUE(late_friend.WaitForAcks(DDS_SECS(10)));
  EXPECT_EQ(TakeValues(reader), std::vector<double>{5.0});
  // The peer's writer that was matched while the reader was being created is believed too.
  early_friend.Write(Summary(3, 5.5));
  ASSERT_TRUE(early_friend.WaitForAcks(DDS_SECS(10)));
  EXPECT_EQ(TakeValues(reader), std::vector<double>{5.5});

  // Unpinned (replaced by a successor): its samples are dropped again.
  pins.Unpin(sd::ParticipantGuid(peer));
  friendly.Write(Summary(4, 6.0));
  ASSERT_TRUE(friendly.WaitForAcks(DDS_SECS(10)));
  EXPECT_TRUE(TakeValues(reader).empty());
  EXPECT_EQ(pins.dropped(), 504u);

  // A reader of an unguarded topic entity sees everything (writers and the operator's topics).
  auto open_topic = sd::MakeTopic<msg::PhaseSummary>(me);
  sd::Reader<msg::PhaseSummary> open(me, open_topic, sd::Qos::LateJoiner(1).KeepLast(1));
  ASSERT_TRUE(open.WaitForWriters(5, DDS_SECS(10)));
  late_foe.Write(Summary(5, 7.0));
  ASSERT_TRUE(late_foe.WaitForAcks(DDS_SECS(10)));
  const auto seen = TakeValues(open);
  EXPECT_NE(std::find(seen.begin(), seen.end(), 7.0), seen.end());
}

// A matched writer's participant is known by its publication handle (what the start handshake
// reads off a peer's status sample).
TEST(PinnedWriters, KnowsTheParticipantOfEachMatchedWriter) {
  sd::Participant me(SAIC_DOMAIN_LAYER_PIN);
  sd::Participant peer(SAIC_DOMAIN_LAYER_PIN);
  sd::DropLog drops("test");
  sd::PinnedWriters pins(me, drops);
  auto topic = sd::MakeTopic<msg::ProcessStatus>(me);
  sd::Reader<msg::ProcessStatus> reader(me, topic);
  auto peer_topic = sd::MakeTopic<msg::ProcessStatus>(peer);
  sd::Writer<msg::ProcessStatus> writer(peer, peer_topic);
  ASSERT_TRUE(reader.WaitForWriters(1, DDS_SECS(10)));
  ASSERT_TRUE(writer.WaitForReaders(1, DDS_SECS(10)));
  msg::ProcessStatus st{};
  std::snprintf(st.name, sizeof st.name, "agent1");
  writer.Write(st);
  ASSERT_TRUE(writer.WaitForAcks(DDS_SECS(10)));
  sd::Samples<msg::ProcessStatus> samples(4);
  ASSERT_EQ(reader.Take(samples), 1u);
  const auto p = pins.ParticipantOf(samples.info(0).publication_handle);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(*p, sd::ParticipantGuid(peer));
  EXPECT_FALSE(pins.ParticipantOf(12345).has_value());
}

// A node's PinnedWriters goes before its participant and so before the guarded readers, while
// samples keep arriving (Cyclone calls the filter on its receive thread as long as a reader of
// the topic lives): from then on every sample is dropped, without touching what is gone, and a
// writer matched or lost later calls no listener of it. Under ASan (tools/sanitize.sh) a filter
// or listener reaching the freed object is a heap-use-after-free.
TEST(PinnedWriters, GoesWhileItsReaderLivesAndAForeignerFloods) {
  sd::Participant me(SAIC_DOMAIN_LAYER_PIN);
  sd::Participant foreign(SAIC_DOMAIN_LAYER_PIN);
  auto topic = sd::MakeTopic<msg::PhaseSummary>(me);
  auto foreign_topic = sd::MakeTopic<msg::PhaseSummary>(foreign);
  sd::Writer<msg::PhaseSummary> flood(foreign, foreign_topic, sd::Qos::LateJoiner(1).KeepLast(1));
  std::optional<sd::Reader<msg::PhaseSummary>> reader;  // outlives the pins, as in a node
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};
  std::thread flooder;
  {
    sd::DropLog drops("test");
    auto pins = std::make_unique<sd::PinnedWriters>(me, drops);
    pins->Guard(topic, "phase summary");
    reader.emplace(me, topic, sd::Qos::LateJoiner(1).KeepLast(2));
    ASSERT_TRUE(reader->WaitForWriters(1, DDS_SECS(10)));
    ASSERT_TRUE(flood.WaitForReaders(1, DDS_SECS(10)));
    flooder = std::thread([&] {
      for (std::uint32_t i = 0; !stop.load(); ++i) {
        flood.Write(Summary(i, 1.0));
        written.fetch_add(1);
      }
    });
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (pins->dropped() < 200 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_GE(pins->dropped(), 200u);  // the filter is at work when it goes
    pins.reset();
  }
  const std::uint64_t at_reset = written.load();
  // More of the flood, a writer matched and one lost after the pins went.
  {
    sd::Writer<msg::PhaseSummary> late(foreign, foreign_topic, sd::Qos::LateJoiner(1));
    ASSERT_TRUE(late.WaitForReaders(1, DDS_SECS(10)));
    late.Write(Summary(1, 2.0));
    ASSERT_TRUE(late.WaitForAcks(DDS_SECS(10)));
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (written.load() < at_reset + 2000 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  stop = true;
  flooder.join();
  EXPECT_GE(written.load(), at_reset + 2000);
  ASSERT_TRUE(flood.WaitForAcks(DDS_SECS(10)));
  EXPECT_TRUE(TakeValues(*reader).empty());  // a closed gate believes no one
}

}  // namespace
