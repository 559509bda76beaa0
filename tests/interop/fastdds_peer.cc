// saic_fastdds_peer: a participant of another DDS vendor (eProsima Fast DDS 2.9) that joins a
// running saic system, as a foreign user would: its types come from idl/saic_topics.idl through
// fastddsgen, and it shares no code with saic (it must not: the generated C++ types live in the
// same namespace saic::msg as saic's aliases of Cyclone's C types).
//   saic_fastdds_peer watch --domain D --seconds S   every topic, each sample printed in
//       saic-ctl echo's text (the durable ones all, the per-step ones and progress the first
//       few of each agent and phase), until S seconds or SIGINT/SIGTERM, then the samples per
//       topic and the code widths seen per agent and budget
//   saic_fastdds_peer set --domain D --bits C [--readers N] [--timeout-s S]   new channel
//       settings (the version after the one ChannelStats reports, a request id of its own),
//       written once N readers matched (1: the channel), then waits until ChannelStats names
//       that request as applied and prints the tick it took effect
// Loopback only, unicast only (dds/README.md, "Another vendor"): the UDPv4 transport alone,
// bound to 127.0.0.1, no multicast locator, the initial peers Cyclone's unicast discovery
// ports on 127.0.0.1 for participant indices 0..32; the participant id is fixed (watch 30,
// set 31), so its ports are too. `watch --fastdds-defaults` leaves Fast DDS's defaults (multicast
// discovery, shared memory): the test's negative control, in its namespace only. Exit codes as
// saic-ctl's: 0 ok, 2 bad usage, 3 nothing came (no sample, no match, not applied in time), 1
// anything else.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "saic_topicsPubSubTypes.h"

namespace {

namespace dds = eprosima::fastdds::dds;
namespace msg = saic::msg;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;
using Clock = std::chrono::steady_clock;

constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2, kExitNothing = 3;
constexpr int kMaxParticipantIndex = 32;  // launch/dds/loopback.xml's MaxAutoParticipantIndex

// --- Names as saic-ctl prints them (saic's tables, written out again: this program is foreign)
const char* KindName(int k) {
  static const char* const names[] = {"none",          "centralized",      "full_information",
                                      "decentralized", "greedy_execution", "done"};
  return k >= 0 && k < 6 ? names[k] : "?";
}
const char* SchemeName(int s) {
  static const char* const names[] = {"centralized", "saic", "cic",
                                      "nocomm",      "pac",  "full_information"};
  return s >= 0 && s < 6 ? names[s] : "?";
}
const char* RoleName(int r) {
  static const char* const names[] = {"environment", "agent", "channel", "coordinator", "ctl"};
  return r >= 0 && r < 5 ? names[r] : "?";
}
const char* StateName(int s) {
  static const char* const names[] = {"starting", "ready", "running", "stopping", "done", "failed"};
  return s >= 0 && s < 6 ? names[s] : "?";
}
const char* ReasonName(int r) {
  static const char* const names[] = {"ok",
                                      "wrong_run",
                                      "wrong_phase",
                                      "wrong_agent",
                                      "stale",
                                      "future",
                                      "too_long",
                                      "lane_out_of_range",
                                      "cell_out_of_range",
                                      "code_out_of_range",
                                      "action_out_of_range",
                                      "budget_out_of_range",
                                      "duplicate",
                                      "out_of_order",
                                      "mismatch",
                                      "bad_value",
                                      "foreign_writer"};
  return r >= 0 && r < 17 ? names[r] : "unknown";
}
unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }
unsigned U(std::uint32_t v) { return v; }

// --- The participant: loopback, unicast, fixed ports ------------------------------------------
Locator_t Loopback(std::uint32_t port) {
  Locator_t l;
  l.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(l, 127, 0, 0, 1);
  l.port = port;
  return l;
}

dds::DomainParticipantQos LoopbackQos(int domain, int participant_id) {
  dds::DomainParticipantQos q;
  q.name("saic_fastdds_peer");
  // No shared-memory transport, no default interfaces: UDPv4 on 127.0.0.1 only.
  q.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  q.transport().user_transports.push_back(udp);
  // The RTPS port mapping (7400 + 250 d + 10 + 2 i for discovery, + 11 + 2 i for data), as
  // Cyclone uses it. With a unicast metatraffic locator given and no multicast one, Fast DDS
  // adds no multicast locator of its own.
  const auto base = static_cast<std::uint32_t>(7400 + 250 * domain);
  const auto id = static_cast<std::uint32_t>(participant_id);
  auto& wire = q.wire_protocol();
  wire.participant_id = participant_id;
  wire.builtin.metatrafficMulticastLocatorList.clear();
  wire.builtin.metatrafficUnicastLocatorList.clear();
  wire.builtin.metatrafficUnicastLocatorList.push_back(Loopback(base + 10 + 2 * id));
  wire.default_multicast_locator_list.clear();
  wire.default_unicast_locator_list.clear();
  wire.default_unicast_locator_list.push_back(Loopback(base + 11 + 2 * id));
  wire.builtin.avoid_builtin_multicast = true;
  wire.builtin.initialPeersList.clear();
  for (std::uint32_t i = 0; i <= kMaxParticipantIndex; ++i)
    if (i != id) wire.builtin.initialPeersList.push_back(Loopback(base + 10 + 2 * i));
  return q;
}

// Deletes the participant and everything in it.
struct ParticipantOwner {
  dds::DomainParticipant* p = nullptr;
  ~ParticipantOwner() {
    if (p == nullptr) return;
    p->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(p);
  }
};

// The QoS a reader of saic's topics asks for: reliable and transient-local for the durable
// recipes (LateJoiner, Status: the latest sample of every instance comes on matching),
// best effort for the per-step and monitor recipes (matches StepTraffic and Monitor); history
// held in memory allocated per sample (the IDL bounds allow 200 KB batches).
dds::DataReaderQos ReaderQos(bool durable, bool reliable) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind =
      durable || reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind =
      durable ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 64;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  q.data_sharing().off();
  return q;
}

std::mutex print_mutex;
volatile std::sig_atomic_t stop_requested = 0;  // SIGINT, SIGTERM: watch reports and ends

// A reader of one topic whose listener hands every valid sample to `on_sample`.
template <class T>
class Watch : public dds::DataReaderListener {
 public:
  explicit Watch(std::function<void(const T&)> on_sample) : on_sample_(std::move(on_sample)) {}
  void on_data_available(dds::DataReader* reader) override {
    T sample;
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) {
        std::lock_guard<std::mutex> lock(print_mutex);
        on_sample_(sample);
      }
  }

 private:
  std::function<void(const T&)> on_sample_;
};

// Registers T's type and makes its topic (once per name).
template <class PubSub>
dds::Topic* MakeTopic(dds::DomainParticipant* p, const std::string& name) {
  dds::TypeSupport type(new PubSub());
  if (type.register_type(p) != ReturnCode_t::RETCODE_OK)
    throw std::runtime_error("register_type failed for " + name);
  dds::Topic* t = p->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("create_topic failed for " + name);
  return t;
}

// --- saic-ctl echo's lines, from the Fast DDS types --------------------------------------------
void PrintPhase(const msg::PhaseControl& c) {
  std::printf(
      "phase_control run %llu phase %u kind %s scheme %d bits %u episodes %llu lanes %u "
      "seed %llu config %s\n",
      U(c.run_id()), U(c.phase_index()), KindName(static_cast<int>(c.kind())),
      static_cast<int>(c.scheme()), c.bits(), U(c.episodes()), c.lanes(), U(c.seed()),
      c.config().c_str());
}
void PrintCodebook(const msg::Codebook& m) {
  std::printf("codebook run %llu agent %u scheme %d bits %u version %u grid %u goal %u\n",
              U(m.run_id()), m.agent_id(), static_cast<int>(m.scheme()), m.bits(), U(m.version()),
              m.grid(), m.goal());
  std::printf("codebook_codes agent %u scheme %d bits %u:", m.agent_id(),
              static_cast<int>(m.scheme()), m.bits());
  for (auto c : m.codes()) std::printf(" %u", c);
  std::printf("\n");
}
void PrintStats(const msg::ChannelStats& s) {
  std::printf(
      "channel run %llu phase %u tick %llu settings version %u (from tick %llu): budget %u "
      "bits, erasure %g, flip %g request %llu\n",
      U(s.run_id()), U(s.phase_index()), U(s.tick()), U(s.settings_version()), U(s.settings_tick()),
      s.budget(), s.erasure(), s.flip(), U(s.settings_request_id()));
}
void PrintStatus(const msg::ProcessStatus& s) {
  std::string drops;
  for (std::size_t r = 1; r < s.drops().size(); ++r)
    if (s.drops()[r] > 0) {
      if (!drops.empty()) drops.append(",");
      drops.append(ReasonName(static_cast<int>(r)))
          .append("=")
          .append(std::to_string(s.drops()[r]));
    }
  std::printf(
      "process_status %s role %s agent %u pid %u run %llu phase %u state %s bits %u drops %s "
      "%s\n",
      s.name().c_str(), RoleName(static_cast<int>(s.role())), s.agent_id(), U(s.pid()),
      U(s.run_id()), U(s.phase_index()), StateName(static_cast<int>(s.state())), s.bits(),
      drops.empty() ? "-" : drops.c_str(), s.detail().c_str());
}
void PrintSummary(const msg::PhaseSummary& m) {
  const auto& v = m.visits();
  std::printf(
      "phase summary run %llu phase %u: %llu ticks, %llu lane-steps, %llu episodes "
      "(%llu stuck, %llu truncated); visits over the last %.0f%% of episodes:",
      U(m.run_id()), U(m.phase_index()), U(m.ticks()), U(m.lane_steps()), U(m.episodes()),
      U(m.stuck_episodes()), U(m.truncated_episodes()), 100 * m.visit_tail_fraction());
  for (std::size_t a = 0; m.cells() > 0 && (a + 1) * m.cells() <= v.size(); ++a) {
    double total = 0;
    for (std::size_t c = 0; c < m.cells(); ++c) total += v[a * m.cells() + c];
    std::printf(" agent %zu %.0f", a + 1, total);
  }
  std::printf("\n");
}
void PrintQTable(const msg::QTable& t) {
  double max = t.q().empty() ? 0.0 : t.q()[0], seen = 0;
  for (double x : t.q()) max = std::max(max, x);
  for (double x : t.visits()) seen += x > 0 ? 1 : 0;
  std::printf(
      "qtable run %llu phase %u agent %u scheme %d bits %u: %u states x %u actions "
      "(%u partner codes), %zu values, max Q %.4f, %.0f of %zu entries visited\n",
      U(t.run_id()), U(t.phase_index()), t.agent_id(), static_cast<int>(t.scheme()), t.bits(),
      U(t.num_states()), t.num_actions(), t.received_codes(), t.q().size(), max, seen,
      t.visits().size());
}
void PrintProgress(const msg::Progress& p) {
  std::printf(
      "progress run %llu phase %u kind %s scheme %s bits %u episodes_done %llu of %llu tick %llu "
      "lane_steps %llu window %.3f s: ended %u mean_return %.4f lane_steps_per_s %.0f\n",
      U(p.run_id()), U(p.phase_index()), KindName(static_cast<int>(p.kind())),
      SchemeName(static_cast<int>(p.scheme())), p.bits(), U(p.episodes_done()), U(p.episodes()),
      U(p.tick()), U(p.lane_steps()), p.window_s(), U(p.window_episodes()), p.window_mean_return(),
      p.lane_steps_per_s());
}
void PrintEvaluated(const msg::Result& r) {
  std::printf("result run %llu scheme %s bits %u objective %.9f optimum %.9f normalized %.6f%s\n",
              U(r.run_id()), SchemeName(static_cast<int>(r.scheme())), r.bits(), r.objective(),
              r.optimum(), r.normalized(), r.is_run_result() ? " (the run's result)" : "");
}
void PrintStepResult(const msg::StepResultBatch& b) {
  std::printf("step_result run %llu phase %u tick %llu episodes_finished %llu lanes %zu\n",
              U(b.run_id()), U(b.phase_index()), U(b.tick()), U(b.episodes_finished()),
              b.lanes().size());
}
void PrintObservation(const msg::ObservationBatch& b) {
  std::printf("observation run %llu agent %u phase %u tick %llu:", U(b.run_id()), b.agent_id(),
              U(b.phase_index()), U(b.tick()));
  for (const auto& o : b.lanes())
    std::printf(" [lane %u ep %u step %u cell %u%s%s]", o.lane(), U(o.episode()), U(o.step()),
                o.cell(), o.pending() ? " pending" : "", o.idle() ? " idle" : "");
  std::printf("\n");
}
void PrintCode(const msg::CodeBatch& b) {
  std::printf("code run %llu agent %u phase %u tick %llu:", U(b.run_id()), b.agent_id(),
              U(b.phase_index()), U(b.tick()));
  for (const auto& c : b.lanes())
    std::printf(" [lane %u code %u/%u bits]", c.lane(), c.code(), c.bits());
  std::printf("\n");
}
void PrintDelivered(const msg::DeliveredBatch& b) {
  std::printf("delivered run %llu to agent %u from %u phase %u tick %llu budget %u:", U(b.run_id()),
              b.agent_id(), b.sender_id(), U(b.phase_index()), U(b.tick()), b.budget());
  for (const auto& d : b.lanes())
    std::printf(" [lane %u code %u/%u bits%s%s]", d.lane(), d.code(), d.bits(),
                d.truncated() ? " truncated" : "", d.erased() ? " erased" : "");
  std::printf("\n");
}
void PrintAction(const msg::ActionBatch& b) {
  std::printf("action run %llu agent %u phase %u tick %llu:", U(b.run_id()), b.agent_id(),
              U(b.phase_index()), U(b.tick()));
  for (const auto& a : b.lanes()) std::printf(" [lane %u action %u]", a.lane(), a.action());
  std::printf("\n");
}

// --- watch ---------------------------------------------------------------------------------
constexpr int kPrintPerStep = 3;  // per-step samples printed per topic, agent and phase

struct Readers {
  std::vector<std::shared_ptr<dds::DataReaderListener>> listeners;
  std::map<std::string, long> counts;                   // samples per topic
  std::map<std::tuple<int, int>, long> code_bits;       // (agent, bits) -> lanes
  std::map<std::tuple<int, int, int>, long> delivered;  // (agent, budget, bits) -> lanes
  std::map<std::tuple<std::string, int, std::uint32_t>, int> printed;  // lines printed

  bool PrintMore(const std::string& topic, int agent, std::uint32_t phase) {
    return printed[{topic, agent, phase}]++ < kPrintPerStep;
  }
};

template <class T, class PubSub>
void Read(dds::DomainParticipant* p, dds::Subscriber* sub, Readers& r, const std::string& name,
          bool durable, bool reliable, std::function<void(const T&)> on_sample) {
  dds::Topic* topic = MakeTopic<PubSub>(p, name);
  auto listener = std::make_shared<Watch<T>>([&r, name, on_sample](const T& s) {
    ++r.counts[name];
    on_sample(s);
  });
  if (sub->create_datareader(topic, ReaderQos(durable, reliable), listener.get()) == nullptr)
    throw std::runtime_error("create_datareader failed for " + name);
  r.listeners.push_back(listener);
}

int RunWatch(int domain, double seconds, bool fastdds_defaults) {
  ParticipantOwner owner;
  owner.p = dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(domain),
      fastdds_defaults ? dds::PARTICIPANT_QOS_DEFAULT : LoopbackQos(domain, 30));
  if (owner.p == nullptr) throw std::runtime_error("create_participant failed");
  dds::DomainParticipant* p = owner.p;
  // The default partition, and the agents' (saic's per-agent topics travel in "agent<i>").
  dds::Subscriber* common = p->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  dds::SubscriberQos agents_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  agents_qos.partition().push_back("agent1");
  agents_qos.partition().push_back("agent2");
  dds::Subscriber* agents = p->create_subscriber(agents_qos);
  if (common == nullptr || agents == nullptr) throw std::runtime_error("create_subscriber failed");
  Readers r;
  // Per-step topics: best effort, the first few samples of each agent printed; the widths counted.
  Read<msg::ObservationBatch, msg::ObservationBatchPubSubType>(
      p, agents, r, "saic_observation", false, false, [&r](const msg::ObservationBatch& b) {
        if (r.PrintMore("saic_observation", b.agent_id(), b.phase_index())) PrintObservation(b);
      });
  Read<msg::CodeBatch, msg::CodeBatchPubSubType>(
      p, agents, r, "saic_code", false, false, [&r](const msg::CodeBatch& b) {
        for (const auto& c : b.lanes()) ++r.code_bits[{b.agent_id(), c.bits()}];
        if (r.PrintMore("saic_code", b.agent_id(), b.phase_index())) PrintCode(b);
      });
  Read<msg::DeliveredBatch, msg::DeliveredBatchPubSubType>(
      p, agents, r, "saic_delivered", false, false, [&r](const msg::DeliveredBatch& b) {
        for (const auto& d : b.lanes()) ++r.delivered[{b.agent_id(), b.budget(), d.bits()}];
        if (r.PrintMore("saic_delivered", b.agent_id(), b.phase_index())) PrintDelivered(b);
      });
  Read<msg::ActionBatch, msg::ActionBatchPubSubType>(
      p, agents, r, "saic_action", false, false, [&r](const msg::ActionBatch& b) {
        if (r.PrintMore("saic_action", b.agent_id(), b.phase_index())) PrintAction(b);
      });
  // The environment writes only the empty batch that ends a phase: every one printed (reliable).
  Read<msg::StepResultBatch, msg::StepResultBatchPubSubType>(p, common, r, "saic_step_result",
                                                             false, true, PrintStepResult);
  Read<msg::Progress, msg::ProgressPubSubType>(
      p, common, r, "saic_progress", false, false, [&r](const msg::Progress& s) {
        if (r.PrintMore("saic_progress", 0, s.phase_index())) PrintProgress(s);
      });
  // Durable topics: every sample.
  Read<msg::PhaseControl, msg::PhaseControlPubSubType>(p, common, r, "saic_phase_control", true,
                                                       true, PrintPhase);
  Read<msg::Codebook, msg::CodebookPubSubType>(p, agents, r, "saic_codebook", true, true,
                                               PrintCodebook);
  Read<msg::ChannelStats, msg::ChannelStatsPubSubType>(p, common, r, "saic_channel_stats", true,
                                                       true, PrintStats);
  Read<msg::ProcessStatus, msg::ProcessStatusPubSubType>(p, common, r, "saic_process_status", true,
                                                         true, PrintStatus);
  Read<msg::PhaseSummary, msg::PhaseSummaryPubSubType>(p, common, r, "saic_phase_summary", true,
                                                       true, PrintSummary);
  Read<msg::QTable, msg::QTablePubSubType>(p, agents, r, "saic_qtable", true, true, PrintQTable);
  Read<msg::Result, msg::ResultPubSubType>(p, common, r, "saic_result", true, true, PrintEvaluated);
  // saic-ctl's settings (LateJoiner): none but our own setter's, which exits at once.
  Read<msg::ChannelSettings, msg::ChannelSettingsPubSubType>(
      p, common, r, "saic_channel_settings", true, true, [](const msg::ChannelSettings& s) {
        std::printf(
            "channel_settings run %llu version %u budget %u erasure %g flip %g request %llu\n",
            U(s.run_id()), U(s.version()), s.budget(), s.erasure(), s.flip(), U(s.request_id()));
      });
  std::fflush(stdout);
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long>(seconds * 1000));
  while (!stop_requested && Clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // Stop the listeners before reporting: delete every reader first.
  for (auto* s : {common, agents}) s->delete_contained_entities();
  std::lock_guard<std::mutex> lock(print_mutex);
  for (const auto& [topic, n] : r.counts) std::printf("summary count %s %ld\n", topic.c_str(), n);
  for (const auto& [k, n] : r.code_bits)
    std::printf("summary code agent %d bits %d lanes %ld\n", std::get<0>(k), std::get<1>(k), n);
  for (const auto& [k, n] : r.delivered)
    std::printf("summary delivered agent %d budget %d bits %d lanes %ld\n", std::get<0>(k),
                std::get<1>(k), std::get<2>(k), n);
  std::fflush(stdout);
  return r.counts.empty() ? kExitNothing : kExitOk;
}

// --- set -----------------------------------------------------------------------------------
int RunSet(int domain, int bits, int readers, double timeout_s) {
  ParticipantOwner owner;
  owner.p = dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(domain), LoopbackQos(domain, 31));
  if (owner.p == nullptr) throw std::runtime_error("create_participant failed");
  dds::DomainParticipant* p = owner.p;
  const auto deadline =
      Clock::now() + std::chrono::milliseconds(static_cast<long>(timeout_s * 1000));

  // 1. The settings in effect, from the channel's statistics (durable: the latest at once).
  dds::Topic* stats_topic = MakeTopic<msg::ChannelStatsPubSubType>(p, "saic_channel_stats");
  dds::Subscriber* sub = p->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  dds::DataReader* stats = sub->create_datareader(stats_topic, ReaderQos(true, true));
  if (stats == nullptr) throw std::runtime_error("create_datareader failed for saic_channel_stats");
  msg::ChannelStats now;
  auto take_stats = [&](msg::ChannelStats& out) {
    bool got = false;
    msg::ChannelStats s;
    dds::SampleInfo info;
    while (stats->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) out = s, got = true;
    return got;
  };
  while (!take_stats(now)) {
    if (Clock::now() > deadline) {
      std::fprintf(stderr, "set: no channel statistics within %.1f s\n", timeout_s);
      return kExitNothing;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  // 2. A writer matched with the channel's reader (reliable, transient-local, as LateJoiner),
  // and with --readers N, N readers (the channel's and watchers').
  dds::Topic* topic = MakeTopic<msg::ChannelSettingsPubSubType>(p, "saic_channel_settings");
  dds::Publisher* pub = p->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  wq.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  wq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 1;
  wq.data_sharing().off();
  dds::DataWriter* writer = pub->create_datawriter(topic, wq);
  if (writer == nullptr) throw std::runtime_error("create_datawriter failed");
  for (dds::PublicationMatchedStatus m;
       writer->get_publication_matched_status(m), m.current_count < readers;) {
    if (Clock::now() > deadline) {
      std::fprintf(stderr, "set: %d of %d readers of saic_channel_settings within %.1f s\n",
                   m.current_count, readers, timeout_s);
      return kExitNothing;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  // 3. The next version, with a request id of our own (random, never 0).
  std::random_device rd;
  std::uint64_t request = 0;
  while (request == 0) request = (static_cast<std::uint64_t>(rd()) << 32) | rd();
  msg::ChannelSettings s;
  s.run_id(0);
  s.version(now.settings_version() + 1);
  s.budget(static_cast<std::uint16_t>(bits));
  s.erasure(now.erasure());
  s.flip(now.flip());
  s.request_id(request);
  if (!writer->write(&s)) throw std::runtime_error("write failed");
  std::printf("set: wrote version %u budget %d request %llu\n", U(s.version()), bits, U(request));
  std::fflush(stdout);

  // 4. Applied when the channel names our request (another request of that version: refused).
  msg::ChannelStats after;
  while (Clock::now() <= deadline) {
    if (take_stats(after) && after.settings_version() >= s.version()) {
      if (after.settings_request_id() != request) {
        std::printf("set: version %u went to another request (%llu)\n", U(after.settings_version()),
                    U(after.settings_request_id()));
        return kExitFailed;
      }
      std::printf("set: version %u budget %u applied from tick %llu (phase %u)\n",
                  U(after.settings_version()), after.budget(), U(after.settings_tick()),
                  U(after.phase_index()));
      return after.budget() == bits ? kExitOk : kExitFailed;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::fprintf(stderr, "set: not applied within %.1f s\n", timeout_s);
  return kExitNothing;
}

int Usage() {
  std::fprintf(stderr,
               "usage: saic_fastdds_peer watch [--fastdds-defaults] --domain D --seconds S\n"
               "       saic_fastdds_peer set --domain D --bits C [--readers N] [--timeout-s S]\n");
  return kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return Usage();
  const std::string mode = argv[1];
  int domain = -1, bits = -1, readers = 1;
  double seconds = 10, timeout_s = 10;
  bool fastdds_defaults = false;
  int i = 2;
  if (i < argc && std::string(argv[i]) == "--fastdds-defaults") fastdds_defaults = true, ++i;
  if ((argc - i) % 2 != 0) return Usage();
  for (; i + 1 < argc; i += 2) {
    const std::string opt = argv[i];
    const char* value = argv[i + 1];
    if (opt == "--domain")
      domain = std::atoi(value);
    else if (opt == "--seconds")
      seconds = std::atof(value);
    else if (opt == "--bits")
      bits = std::atoi(value);
    else if (opt == "--readers")
      readers = std::atoi(value);
    else if (opt == "--timeout-s")
      timeout_s = std::atof(value);
    else
      return Usage();
  }
  if (domain < 0 || domain > 230) return Usage();
  std::printf("saic_fastdds_peer %s: domain %d\n", mode.c_str(), domain);
  try {
    if (mode == "watch") {
      std::signal(SIGINT, [](int) { stop_requested = 1; });
      std::signal(SIGTERM, [](int) { stop_requested = 1; });
      return RunWatch(domain, seconds, fastdds_defaults);
    }
    if (mode == "set" && bits >= 1 && bits <= 16 && readers >= 1)
      return RunSet(domain, bits, readers, timeout_s);
    return Usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "saic_fastdds_peer: %s\n", e.what());
    return kExitFailed;
  }
}
