// Unit tests of the saic::dds RAII layer: the error path (every failure names the call, the
// code's text and the entity), the configuration choice, the QoS recipes, partitions, an
// in-process round trip, the shutdown signal, and the pcap reader of the multicast-off test.
// Each test that creates a participant uses a domain of its own (ctest runs them in parallel).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pcap_summary.h"
#include "saic/dds/dds.h"
#include "saic/dds/topics.h"  // the protocol's topics, over the transport
#include "saic/dds/types.h"

namespace sd = saic::dds;
namespace msg = saic::msg;

namespace {

// Distinct domains per test, from the table in tests/domains.cmake (compile definitions).
constexpr dds_domainid_t kDomainErrors = SAIC_DOMAIN_LAYER_ERRORS;
constexpr dds_domainid_t kDomainTopicName = SAIC_DOMAIN_LAYER_TOPIC_NAME;
constexpr dds_domainid_t kDomainQos = SAIC_DOMAIN_LAYER_QOS;
constexpr dds_domainid_t kDomainBound = SAIC_DOMAIN_LAYER_BOUND;
constexpr dds_domainid_t kDomainConfigMismatch = SAIC_DOMAIN_LAYER_CONFIG_MISMATCH;
constexpr dds_domainid_t kDomainPartitions = SAIC_DOMAIN_LAYER_PARTITIONS;
constexpr dds_domainid_t kDomainRoundTrip = SAIC_DOMAIN_LAYER_ROUND_TRIP;
constexpr dds_domainid_t kDomainSignal = SAIC_DOMAIN_LAYER_SIGNAL;
constexpr dds_domainid_t kDomainBadConfig = SAIC_DOMAIN_LAYER_BAD_CONFIG;
constexpr dds_domainid_t kDomainWaitSet = SAIC_DOMAIN_LAYER_WAITSET;
constexpr dds_domainid_t kDomainSizing = SAIC_DOMAIN_LAYER_SIZING;
constexpr dds_domainid_t kDomainMatch = SAIC_DOMAIN_LAYER_MATCH;

// Runs f, expects an sd::Error, returns it.
template <class F>
sd::Error CatchError(F&& f) {
  try {
    f();
  } catch (const sd::Error& e) {
    return e;
  }
  ADD_FAILURE() << "no saic::dds::Error thrown";
  return sd::Error("none", DDS_RETCODE_ERROR, "");
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Unsets CYCLONEDDS_URI for one test and restores it afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_)
      setenv(name_.c_str(), old_.c_str(), 1);
    else
      unsetenv(name_.c_str());
  }

 private:
  std::string name_, old_;
  bool had_ = false;
};

// --- Error and Check -------------------------------------------------------------------------

TEST(DdsError, MessageNamesCallTextCodeAndSubject) {
  const sd::Error e =
      CatchError([] { sd::Check(DDS_RETCODE_BAD_PARAMETER, "dds_foo", "topic 'x'"); });
  EXPECT_EQ(std::string(e.what()), "dds_foo failed on topic 'x': Bad Parameter (code -3)");
  EXPECT_EQ(e.call(), "dds_foo");
  EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
  EXPECT_EQ(e.subject(), "topic 'x'");
}

TEST(DdsError, CheckPassesHandlesAndCounts) {
  EXPECT_EQ(sd::Check(0, "dds_x", "s"), 0);
  EXPECT_EQ(sd::Check(12345, "dds_x", "s"), 12345);
}

TEST(DdsError, WriterOnDeletedParticipantThrowsNamingTheCall) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainErrors);
  auto topic = sd::MakeTopic<msg::ObservationBatch>(participant);
  sd::Publisher publisher(participant, {"agent1"});
  // The participant goes away behind the wrappers' backs (and its children with it).
  ASSERT_EQ(dds_delete(participant.handle()), DDS_RETCODE_OK);
  const sd::Error e = CatchError([&] { sd::Writer<msg::ObservationBatch> w(publisher, topic); });
  EXPECT_EQ(e.call(), "dds_create_writer");
  EXPECT_LT(e.code(), 0);
  EXPECT_TRUE(Contains(e.what(), "dds_create_writer failed on writer of topic 'saic_observation'"))
      << e.what();
  EXPECT_TRUE(Contains(e.what(), dds_strretcode(e.code()))) << e.what();
  // Creating anything else on the dead participant fails the same way.
  const sd::Error e2 = CatchError([&] { sd::Subscriber s(participant); });
  EXPECT_EQ(e2.call(), "dds_create_subscriber");
  // The wrappers' destructors then meet deleted handles: no throw, no crash.
}

TEST(DdsError, InvalidTopicNameThrowsWithTheName) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainTopicName);
  const sd::Error e =
      CatchError([&] { sd::Topic<msg::Codebook> t(participant, "no spaces allowed"); });
  EXPECT_EQ(e.call(), "dds_create_topic");
  EXPECT_EQ(e.code(), DDS_RETCODE_BAD_PARAMETER);
  EXPECT_TRUE(Contains(e.what(), "topic 'no spaces allowed'")) << e.what();
}

TEST(DdsError, InconsistentQosThrowsAtCreation) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainQos);
  auto topic = sd::MakeTopic<msg::ActionBatch>(participant);
  sd::Qos bad = sd::Qos::StepTraffic();
  bad.ResourceLimits(2, DDS_LENGTH_UNLIMITED, 4);  // max_samples < max_samples_per_instance
  const sd::Error e = CatchError([&] { sd::Reader<msg::ActionBatch> r(participant, topic, bad); });
  EXPECT_EQ(e.call(), "dds_create_reader");
  EXPECT_EQ(e.code(), DDS_RETCODE_INCONSISTENT_POLICY);
  EXPECT_TRUE(Contains(e.what(), "reader of topic 'saic_action'")) << e.what();
}

TEST(DdsError, WritingMoreLanesThanTheBoundThrows) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainBound);
  auto topic = sd::MakeTopic<msg::ActionBatch>(participant);
  sd::Writer<msg::ActionBatch> writer(participant, topic, sd::Qos::StepTraffic());
  std::vector<msg::ActionLane> lanes(msg::kMaxLanes + 1);
  msg::ActionBatch batch{};
  sd::Borrow(batch.lanes, lanes);
  const sd::Error e = CatchError([&] { writer.Write(batch); });
  EXPECT_EQ(e.call(), "dds_write");
  EXPECT_TRUE(Contains(e.what(), "writer of topic 'saic_action'")) << e.what();
  lanes.resize(msg::kMaxLanes);
  sd::Borrow(batch.lanes, lanes);
  EXPECT_NO_THROW(writer.Write(batch));
}

TEST(DdsError, SecondParticipantWithAnotherConfigIsRefused) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant first(kDomainConfigMismatch);
  sd::Participant same(kDomainConfigMismatch);  // same config: shares the domain
  const sd::Error e = CatchError([] {
    sd::Participant other(kDomainConfigMismatch,
                          {.extra_config = "<CycloneDDS><Domain Id=\"any\"><Discovery>"
                                           "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
                                           "</Discovery></Domain></CycloneDDS>"});
  });
  EXPECT_EQ(e.call(), "dds_create_domain");
  EXPECT_TRUE(Contains(e.what(), "another config")) << e.what();
}

TEST(DdsError, InvalidConfigurationThrowsFromCreateDomain) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  const sd::Error e = CatchError([] {
    sd::Participant p(
        kDomainBadConfig,
        {.extra_config = "<CycloneDDS><Domain Id=\"any\"><General>"
                         "<NoSuchSetting>1</NoSuchSetting></General></Domain></CycloneDDS>"});
  });
  EXPECT_EQ(e.call(), "dds_create_domain");
  EXPECT_TRUE(Contains(e.what(), "domain " + std::to_string(kDomainBadConfig))) << e.what();
}

TEST(DdsError, AttachingADeletedEntityThrows) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainWaitSet);
  sd::WaitSet waitset(participant);
  sd::GuardCondition guard(participant);
  const dds_entity_t h = guard.handle();
  guard.Close();
  const sd::Error e = CatchError([&] { waitset.Attach(h, 5); });
  EXPECT_EQ(e.call(), "dds_waitset_attach");
}

// --- configuration ---------------------------------------------------------------------------

TEST(DdsConfig, EmbeddedConfigIsTheFileInTheTree) {
  std::ifstream in{std::string(sd::LoopbackConfigPath())};
  ASSERT_TRUE(in) << sd::LoopbackConfigPath();
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), sd::LoopbackConfig()) << "rebuild: launch/dds/loopback.xml changed";
  for (const char* needle :
       {"<NetworkInterface name=\"lo\"/>", "<AllowMulticast>false</AllowMulticast>",
        "<ParticipantIndex>auto</ParticipantIndex>",
        "<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>", "<Peer address=\"127.0.0.1\"/>",
        "<Domain Id=\"any\">"})
    EXPECT_TRUE(Contains(std::string(sd::LoopbackConfig()), needle)) << needle;
}

TEST(DdsConfig, WithoutEnvironmentTheEmbeddedConfigThenTheGuard) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  EXPECT_FALSE(sd::UsesEnvironmentConfig());
  const std::string first = std::string(sd::kProjectDefaults) + ",";
  EXPECT_EQ(sd::EffectiveConfig(),
            first + std::string(sd::LoopbackConfig()) + "," + std::string(sd::kMulticastGuard));
  EXPECT_EQ(sd::EffectiveConfig("<X/>"), first + std::string(sd::LoopbackConfig()) + ",<X/>," +
                                             std::string(sd::kMulticastGuard));
}

TEST(DdsConfig, EmptyEnvironmentCountsAsUnset) {
  ScopedEnv env("CYCLONEDDS_URI", "");
  EXPECT_FALSE(sd::UsesEnvironmentConfig());
}

TEST(DdsConfig, EnvironmentReplacesTheBaseButNotTheGuard) {
  ScopedEnv env("CYCLONEDDS_URI", "file:///somewhere/ns.xml");
  EXPECT_TRUE(sd::UsesEnvironmentConfig());
  EXPECT_EQ(sd::EffectiveConfig(), std::string(sd::kProjectDefaults) +
                                       ",file:///somewhere/ns.xml," +
                                       std::string(sd::kMulticastGuard));
}

// What Cyclone really uses: its config trace lists every setting with the value it took.
std::string ReceiveBufferSizeOfADomain(const std::string& trace_file) {
  std::remove(trace_file.c_str());
  {
    sd::Participant p(
        kDomainSizing,
        {.extra_config = "<CycloneDDS><Domain Id=\"any\"><Tracing><Category>config"
                         "</Category><OutputFile>" +
                         trace_file + "</OutputFile></Tracing></Domain></CycloneDDS>"});
  }
  std::ifstream in(trace_file);
  std::string line;
  const std::string key = "Domain/Sizing/ReceiveBufferSize/#text: ";
  while (std::getline(in, line))
    if (auto at = line.find(key); at != std::string::npos) {
      const std::string value = line.substr(at + key.size());
      return value.substr(0, value.find(" {"));
    }
  return "not in the trace";
}

TEST(DdsConfig, TheProjectsReceiveBufferSizeAppliesAndAConfigMayOverrideIt) {
  const std::string trace = testing::TempDir() + "saic_sizing_trace.log";
  {
    ScopedEnv env("CYCLONEDDS_URI", nullptr);
    EXPECT_EQ(ReceiveBufferSizeOfADomain(trace), "256 KiB");
  }
  {  // a base configuration that says otherwise wins (it comes after the project's defaults)
    const std::string uri = "file://" + std::string(sd::LoopbackConfigPath()) +
                            ",<CycloneDDS><Domain Id=\"any\"><Sizing><ReceiveBufferSize>512KiB"
                            "</ReceiveBufferSize></Sizing></Domain></CycloneDDS>";
    ScopedEnv env("CYCLONEDDS_URI", uri.c_str());
    EXPECT_EQ(ReceiveBufferSizeOfADomain(trace), "512 KiB");
  }
  std::remove(trace.c_str());
}

// --- QoS recipes and partitions ------------------------------------------------------------

TEST(DdsQos, RecipesAreWhatTheySay) {
  const sd::Qos step = sd::Qos::StepTraffic();
  EXPECT_TRUE(step.reliable());
  EXPECT_EQ(step.durability(), DDS_DURABILITY_VOLATILE);
  EXPECT_EQ(step.history_kind(), DDS_HISTORY_KEEP_LAST);  // writes from listeners never block
  EXPECT_EQ(step.history_depth(), sd::Qos::kStepDepth);

  const sd::Qos late = sd::Qos::LateJoiner();
  EXPECT_TRUE(late.reliable());
  EXPECT_EQ(late.durability(), DDS_DURABILITY_TRANSIENT_LOCAL);
  EXPECT_EQ(late.history_kind(), DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(late.history_depth(), 1);
  dds_duration_t cleanup;
  dds_history_kind_t kind;
  int32_t depth = 0, a, b, c;
  ASSERT_TRUE(dds_qget_durability_service(late.get(), &cleanup, &kind, &depth, &a, &b, &c));
  EXPECT_EQ(kind, DDS_HISTORY_KEEP_LAST);
  EXPECT_EQ(depth, 1);

  const sd::Qos status = sd::Qos::Status(DDS_SECS(3));
  dds_liveliness_kind_t lk;
  dds_duration_t lease = 0;
  ASSERT_TRUE(dds_qget_liveliness(status.get(), &lk, &lease));
  EXPECT_EQ(lk, DDS_LIVELINESS_AUTOMATIC);
  EXPECT_EQ(lease, DDS_SECS(3));
  EXPECT_EQ(status.durability(), DDS_DURABILITY_TRANSIENT_LOCAL);

  EXPECT_FALSE(sd::Qos::Monitor().reliable());

  sd::Qos copy = late;  // copies are deep
  copy.KeepLast(5);
  EXPECT_EQ(late.history_depth(), 1);
  EXPECT_EQ(copy.history_depth(), 5);
}

TEST(DdsQos, PartitionsLiveOnThePublisherAndSubscriber) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainPartitions);
  auto topic = sd::MakeTopic<msg::CodeBatch>(participant);
  sd::Publisher publisher(participant, {sd::AgentPartition(1)});
  sd::Subscriber subscriber(participant, {sd::AgentPartition(1), sd::AgentPartition(2)});
  EXPECT_EQ(sd::Qos::Of(publisher.handle()).partitions(), std::vector<std::string>{"agent1"});
  EXPECT_EQ(sd::Qos::Of(subscriber.handle()).partitions(),
            (std::vector<std::string>{"agent1", "agent2"}));
  EXPECT_EQ(publisher.description(), "publisher in partition 'agent1'");
  EXPECT_EQ(subscriber.description(), "subscriber in partitions 'agent1','agent2'");
  EXPECT_THROW(sd::AgentPartition(0), std::invalid_argument);
}

// --- an in-process round trip ----------------------------------------------------------------

TEST(DdsRoundTrip, TakeAndLoanSeeWhatWasWritten) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainRoundTrip);
  auto topic = sd::MakeTopic<msg::DeliveredBatch>(participant);
  sd::Publisher publisher(participant, {"agent2"});
  sd::Subscriber subscriber(participant, {"agent2"});
  sd::Subscriber elsewhere(participant, {"agent1"});
  sd::Writer<msg::DeliveredBatch> writer(publisher, topic, sd::Qos::StepTraffic());
  sd::Reader<msg::DeliveredBatch> reader(subscriber, topic, sd::Qos::StepTraffic());
  sd::Reader<msg::DeliveredBatch> other(elsewhere, topic, sd::Qos::StepTraffic());
  ASSERT_TRUE(writer.WaitForReaders(1, DDS_SECS(5)));
  EXPECT_EQ(writer.matched_readers(), 1u);  // not the one in partition agent1

  std::vector<msg::DeliveredLane> lanes(3);
  for (std::uint16_t l = 0; l < 3; ++l) {
    lanes[l].lane = l;
    lanes[l].code = static_cast<std::uint16_t>(l + 1);
    lanes[l].bits = 2;
    lanes[l].erased = l == 1;
  }
  msg::DeliveredBatch batch{};
  batch.run_id = 9;
  batch.agent_id = 2;
  batch.sender_id = 1;
  batch.budget = 2;
  for (std::uint64_t t = 0; t < 5; ++t) {
    batch.tick = t;
    sd::Borrow(batch.lanes, lanes);
    writer.Write(batch);
  }
  ASSERT_TRUE(writer.WaitForAcks(DDS_SECS(5)));

  sd::WaitSet waitset(participant);
  waitset.Attach(reader.condition(), 7);
  const auto& woke = waitset.Wait(DDS_SECS(5));
  ASSERT_EQ(woke.size(), 1u);
  EXPECT_EQ(woke[0], 7);

  sd::Samples<msg::DeliveredBatch> samples(2);  // smaller than what is there: take in rounds
  std::vector<std::uint64_t> ticks;
  EXPECT_EQ(reader.Read(samples), 2u);  // Read leaves them in the reader
  while (reader.Take(samples) > 0)
    for (std::size_t i = 0; i < samples.size(); ++i) {
      ASSERT_TRUE(samples.valid(i));
      ticks.push_back(samples[i].tick);
      const auto view = sd::View(samples[i].lanes);
      ASSERT_EQ(view.size(), 3u);
      EXPECT_EQ(view[2].code, 3);
      EXPECT_TRUE(view[1].erased);
      EXPECT_EQ(samples[i].sender_id, 1);
    }
  EXPECT_EQ(ticks, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));

  batch.tick = 99;
  writer.Write(batch);
  ASSERT_TRUE(writer.WaitForAcks(DDS_SECS(5)));
  waitset.Wait(DDS_SECS(5));
  {
    auto loan = reader.TakeLoan(4);
    ASSERT_EQ(loan.size(), 1u);
    EXPECT_EQ(loan[0].tick, 99u);
    EXPECT_EQ(sd::View(loan[0].lanes).size(), 3u);
  }
  sd::Samples<msg::DeliveredBatch> none(4);
  EXPECT_EQ(other.Take(none), 0u) << "a reader in partition agent1 got agent2's traffic";
}

// --- which readers are matched ------------------------------------------------------------

// Why the environment waits for a tagged reader, not a count (CentralObservationsTag): a killed
// process's reader stays matched until its participant's lease runs out, so a count can be
// reached while the reader meant is not there yet. The reader here is a saic_dds_peer's, killed
// with SIGKILL (no goodbye on the wire).
TEST(DdsMatch, AKilledProcesssReaderStaysMatchedAndATagTellsReadersApart) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::Participant participant(kDomainMatch);
  auto topic = sd::MakeTopic<msg::ObservationBatch>(participant);
  sd::Publisher publisher(participant, {sd::AgentPartition(1)});
  sd::Writer<msg::ObservationBatch> writer(publisher, topic);

  const std::string domain = std::to_string(kDomainMatch);
  const char* argv[] = {
      SAIC_DDS_PEER,      "--role",  "listen", "--domain",  domain.c_str(), "--topics",
      "saic_observation", "--agent", "1",      "--seconds", "60",           nullptr};
  pid_t child = 0;
  ASSERT_EQ(posix_spawn(&child, SAIC_DDS_PEER, nullptr, nullptr, const_cast<char**>(argv), environ),
            0);
  const bool matched = writer.WaitForReaders(1, DDS_SECS(20));
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(matched) << "the peer's reader never matched";
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(writer.matched_readers(), 1u) << "the killed process's reader is still counted";
  EXPECT_FALSE(writer.WaitForTaggedReader("phase 7", DDS_MSECS(200)));

  sd::Subscriber subscriber(participant, {sd::AgentPartition(1)});
  sd::Qos qos = sd::Qos::Of(topic.handle());
  qos.UserData("phase 7");
  sd::Reader<msg::ObservationBatch> tagged(subscriber, topic, qos);
  EXPECT_EQ(sd::Qos::Of(tagged.handle()).user_data(), "phase 7");
  EXPECT_TRUE(writer.WaitForTaggedReader("phase 7", DDS_SECS(5)));
  EXPECT_FALSE(writer.WaitForTaggedReader("phase 8", DDS_MSECS(200)));
  std::vector<std::string> tags = sd::detail::MatchedReaderUserData(writer);
  std::sort(tags.begin(), tags.end());
  EXPECT_EQ(tags, (std::vector<std::string>{"", "phase 7"}));  // the dead one has no tag
}

// --- shutdown signal -----------------------------------------------------------------------

TEST(DdsShutdown, SigtermWakesTheWaitSet) {
  ScopedEnv env("CYCLONEDDS_URI", nullptr);
  sd::ShutdownSignal::Install();
  sd::ShutdownSignal::Reset();
  sd::Participant participant(kDomainSignal);
  sd::WaitSet waitset(participant);
  EXPECT_TRUE(waitset.Wait(DDS_MSECS(50)).empty());  // nothing yet: a timeout
  ASSERT_EQ(std::raise(SIGTERM), 0);
  ASSERT_EQ(std::raise(SIGTERM), 0);  // a duplicate at once is ignored (else we would be dead)
  const auto& woke = waitset.Wait(DDS_SECS(5));
  ASSERT_EQ(woke.size(), 1u);
  EXPECT_EQ(woke[0], sd::WaitSet::kShutdown);
  EXPECT_TRUE(waitset.shutdown());
  // A wait for readers gives up at once too.
  auto topic = sd::MakeTopic<msg::PhaseControl>(participant);
  sd::Writer<msg::PhaseControl> writer(participant, topic, sd::Qos::LateJoiner());
  EXPECT_FALSE(writer.WaitForReaders(1, DDS_SECS(10)));
  sd::ShutdownSignal::Reset();
  EXPECT_FALSE(sd::ShutdownSignal::requested());
  EXPECT_TRUE(waitset.Wait(DDS_MSECS(50)).empty());
}

// --- the pcap reader of the multicast-off test ------------------------------------------------

// Writes a pcap like Cyclone's with one sent UDP packet per destination.
void WritePcap(const std::string& path,
               const std::vector<std::pair<std::array<std::uint8_t, 4>, int>>& dsts) {
  std::ofstream out(path, std::ios::binary);
  const std::uint32_t hdr[6] = {0xa1b2c3d4u, 0x00040002u, 0, 0, 65535, 101};
  out.write(reinterpret_cast<const char*>(hdr), sizeof hdr);
  for (const auto& [ip, port] : dsts) {
    unsigned char pkt[28 + 4] = {};
    pkt[0] = 0x45;
    pkt[8] = 255;
    pkt[9] = 17;
    pkt[12] = 127, pkt[15] = 1;
    for (int i = 0; i < 4; ++i) pkt[16 + i] = ip[i];
    pkt[22] = static_cast<unsigned char>(port >> 8), pkt[23] = static_cast<unsigned char>(port);
    const std::uint32_t rec[4] = {0, 0, sizeof pkt, sizeof pkt};
    out.write(reinterpret_cast<const char*>(rec), sizeof rec);
    out.write(reinterpret_cast<const char*>(pkt), sizeof pkt);
  }
}

TEST(DdsPcap, SummaryCountsMulticastAndLoopback) {
  const std::string path = ::testing::TempDir() + "saic_dds_pcap_test.pcap";
  WritePcap(path, {{{127, 0, 0, 1}, 7410}, {{239, 255, 0, 1}, 7400}, {{127, 0, 0, 1}, 7401}});
  const auto s = saic::dds::testing::Summarize(path, {7400, 7401});
  EXPECT_EQ(s.packets, 3);
  EXPECT_EQ(s.sent, 3);
  EXPECT_EQ(s.sent_to_loopback, 2);
  EXPECT_EQ(s.multicast, 1);
  EXPECT_EQ(s.to_ports, 2);
  std::remove(path.c_str());
}

}  // namespace
