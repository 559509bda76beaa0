// saic_dds_peer: the test program of the multi-process DDS tests (tests/dds/*.sh). One role per
// run, each a short numbered list over the saic::dds layer, every check printed; exit code 0
// when the role's checks pass, 1 when one fails, 2 on a usage or DDS error.
//
//   --role writer           publishes --samples ObservationBatch samples of --lanes lanes in
//                           partition agent<--agent>, after a reader matched
//   --role reader           receives them and checks count, order and every field
//   --role codebook-writer  publishes Codebook versions 1..--versions (LateJoiner recipe) of
//                           instance (run 7, agent, SAIC, B=2) and 1..2 of (..., B=3), then
//                           touches --ready and stays until SIGINT/SIGTERM (or --seconds)
//   --role codebook-reader  a late joiner: expects exactly the latest version of each instance
//                           (--expect latest), or nothing at all (--expect none)
//   --role intruder         writes samples of run 1 that no genuine process would send on the
//                           per-step topics of both agent partitions, for --seconds; reports
//                           the writers DDS Security refused and the most readers they matched
//   --role control-intruder writes control and end-of-phase samples of run 1 that no genuine
//                           process would send (codebooks, Q-tables, phase summaries, step
//                           results, channel settings), for --seconds
//   --role listen           readers on --topics in agent<--agent> (0: both agents' partitions)
//                           for --seconds: prints per topic refused or the writers matched and
//                           the samples received, then a total (the tests of security/)
//   --role access           creates one endpoint (--access read|write, --topic, partition
//                           agent<--agent> or the default one with --agent 0): exit 0 when
//                           allowed, 3 when DDS Security refuses it
//   --role flood            a participant that joins a running system and writes well-formed
//                           (the run's own samples, altered) and malformed samples on every
//                           topic in every partition as fast as it can, for --seconds (flood.h)
//   --role probe            a participant with the default configuration that checks it really
//                           is loopback-only: its sockets, the kernel's multicast memberships and
//                           a packet capture of its own traffic (see multicast_off_test.sh)
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "flood.h"
#include "pcap_summary.h"
#include "saic/dds/dds.h"
#include "saic/dds/topics.h"  // the protocol's topics, over the transport
#include "saic/dds/types.h"

namespace sd = saic::dds;
namespace msg = saic::msg;

namespace {

struct Options {
  std::string role;
  int domain = -1;
  int samples = 200;
  int lanes = 64;
  int agent = 1;
  int versions = 3;
  double seconds = 30.0;
  std::string expect = "latest";
  std::string ready;
  std::string pcap;
  int peers = 1;
  int agents = 2;
  bool decoy = false;
  std::vector<std::string> topics = {"saic_code", "saic_delivered"};
  std::string topic = "saic_code";
  std::string access = "read";
};

constexpr std::uint64_t kRunId = 7;

int failures = 0;
void Expect(bool ok, const std::string& what) {
  if (!ok) {
    ++failures;
    std::printf("FAIL: %s\n", what.c_str());
  }
}

dds_duration_t Seconds(double s) { return static_cast<dds_duration_t>(s * 1e9); }

// --- ObservationBatch exchange -------------------------------------------------------------

// The content of lane l at tick t: every field depends on both, so a mix-up shows.
msg::ObservationLane ExpectedLane(std::uint64_t t, int l) {
  msg::ObservationLane x{};
  x.reward = static_cast<double>(t * 64 + static_cast<std::uint64_t>(l)) * 0.25;
  x.episode = static_cast<std::uint32_t>(t * 7 + static_cast<std::uint64_t>(l));
  x.step = static_cast<std::uint32_t>(t % 100);
  x.lane = static_cast<std::uint16_t>(l);
  x.cell = static_cast<std::uint16_t>(1 + (t + static_cast<std::uint64_t>(l)) % 64);
  x.pending = (t + static_cast<std::uint64_t>(l)) % 2 == 0;
  x.terminated = l % 3 == 0;
  x.truncated = l % 5 == 0;
  x.stuck = l % 7 == 0;
  x.final_observation = l % 11 == 0;
  x.idle = (t + static_cast<std::uint64_t>(l)) % 13 == 0;
  return x;
}

bool SameLane(const msg::ObservationLane& a, const msg::ObservationLane& b) {
  return a.reward == b.reward && a.episode == b.episode && a.step == b.step && a.lane == b.lane &&
         a.cell == b.cell && a.pending == b.pending && a.terminated == b.terminated &&
         a.truncated == b.truncated && a.stuck == b.stuck &&
         a.final_observation == b.final_observation && a.idle == b.idle;
}

int RunWriter(const Options& o) {
  // 1. participant, with the project's configuration
  sd::Participant participant(o.domain);
  // 2. the topic, with its recipe (StepTraffic)
  auto topic = sd::MakeTopic<msg::ObservationBatch>(participant);
  // 3. a publisher in the agent's partition
  sd::Publisher publisher(participant, {sd::AgentPartition(o.agent)});
  // 4. the writer, with its QoS spelled out
  sd::Writer<msg::ObservationBatch> writer(publisher, topic, sd::Qos::StepTraffic());
  // 5. wait for the reader, then write
  if (!writer.WaitForReaders(1, Seconds(15))) {
    std::printf("writer: no reader matched within 15 s\n");
    return 1;
  }
  std::vector<msg::ObservationLane> lanes(static_cast<std::size_t>(o.lanes));
  msg::ObservationBatch batch{};
  batch.run_id = kRunId;
  batch.agent_id = static_cast<std::uint16_t>(o.agent);
  batch.phase_index = 1;
  for (int t = 0; t < o.samples; ++t) {
    for (int l = 0; l < o.lanes; ++l) lanes[l] = ExpectedLane(static_cast<std::uint64_t>(t), l);
    batch.tick = static_cast<std::uint64_t>(t);
    sd::Borrow(batch.lanes, lanes);
    writer.Write(batch);
    // The recipe is keep-last (writes never block): like the lockstep protocol, stay within
    // the history's depth of what the reader acknowledged.
    if ((t + 1) % (sd::Qos::kStepDepth / 4) == 0 && !writer.WaitForAcks(Seconds(15))) {
      std::printf("writer: sample %d not acknowledged within 15 s\n", t);
      return 1;
    }
  }
  // 6. do not leave before the reader has everything
  const bool acked = writer.WaitForAcks(Seconds(15));
  std::printf("writer: wrote %d samples of %d lanes, %s\n", o.samples, o.lanes,
              acked ? "all acknowledged" : "NOT acknowledged");
  return acked ? 0 : 1;
}

int RunReader(const Options& o) {
  // 1. participant
  sd::Participant participant(o.domain);
  // 2. topic
  auto topic = sd::MakeTopic<msg::ObservationBatch>(participant);
  // 3. a subscriber in the agent's partition
  sd::Subscriber subscriber(participant, {sd::AgentPartition(o.agent)});
  // 4. the reader
  // (keep-all here: this reader must see every sample however late it takes them)
  sd::Reader<msg::ObservationBatch> reader(subscriber, topic, sd::Qos::StepTraffic().KeepAll());
  // 5. a waitset on its data (and on Ctrl-C)
  sd::WaitSet waitset(participant);
  waitset.Attach(reader.condition(), 1);

  sd::Samples<msg::ObservationBatch> samples(16);
  std::uint64_t next_tick = 0;
  int received = 0, bad_content = 0, out_of_order = 0;
  auto take_all = [&] {
    while (reader.Take(samples) > 0)
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples.valid(i)) continue;
        const msg::ObservationBatch& b = samples[i];
        ++received;
        if (b.tick != next_tick) ++out_of_order;
        next_tick = b.tick + 1;
        bool ok = b.run_id == kRunId && b.agent_id == o.agent && b.phase_index == 1 &&
                  static_cast<int>(b.lanes._length) == o.lanes;
        const auto view = sd::View(b.lanes);
        for (std::size_t l = 0; ok && l < view.size(); ++l)
          ok = SameLane(view[l], ExpectedLane(b.tick, static_cast<int>(l)));
        bad_content += !ok;
      }
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  while (received < o.samples && !waitset.shutdown() &&
         std::chrono::steady_clock::now() < deadline) {
    waitset.Wait(DDS_MSECS(200));
    take_all();
  }
  // 6. nothing more may come
  waitset.Wait(DDS_MSECS(300));
  take_all();
  std::printf("reader: received %d of %d samples (%d with wrong content, %d out of order)\n",
              received, o.samples, bad_content, out_of_order);
  Expect(received == o.samples, "sample count");
  Expect(bad_content == 0, "sample content");
  Expect(out_of_order == 0, "sample order");
  return failures == 0 ? 0 : 1;
}

// --- Codebook late joiner ------------------------------------------------------------------

msg::Codebook MakeCodebook(int agent, int bits, std::uint32_t version,
                           std::vector<std::uint16_t>& codes) {
  msg::Codebook cb{};
  cb.run_id = kRunId;
  cb.agent_id = static_cast<std::uint16_t>(agent);
  cb.scheme = saic_msg_SCHEME_SAIC;
  cb.bits = static_cast<std::uint8_t>(bits);
  cb.version = version;
  cb.grid = 8;
  cb.goal = 22;
  codes.resize(64);
  for (std::size_t k = 0; k < codes.size(); ++k)
    codes[k] = static_cast<std::uint16_t>((k + version) % (1u << bits));
  sd::Borrow(cb.codes, codes);
  return cb;
}

int RunCodebookWriter(const Options& o) {
  // 1. participant
  sd::Participant participant(o.domain);
  // 2. topic with the LateJoiner recipe
  auto topic = sd::MakeTopic<msg::Codebook>(participant);
  // 3. publisher in the agent's partition
  sd::Publisher publisher(participant, {sd::AgentPartition(o.agent)});
  // 4. writer: reliable, transient-local, durability service keep-last 1
  sd::Writer<msg::Codebook> writer(publisher, topic, sd::Qos::LateJoiner());
  // 5. publish versions 1..V of (B=2) and 1..2 of (B=3), before anyone listens
  std::vector<std::uint16_t> codes;
  for (int v = 1; v <= o.versions; ++v)
    writer.Write(MakeCodebook(o.agent, 2, static_cast<std::uint32_t>(v), codes));
  for (int v = 1; v <= 2; ++v)
    writer.Write(MakeCodebook(o.agent, 3, static_cast<std::uint32_t>(v), codes));
  std::printf(
      "codebook-writer: published versions 1..%d (B=2) and 1..2 (B=3), %u readers matched\n",
      o.versions, writer.matched_readers());
  std::fflush(stdout);
  if (!o.ready.empty()) std::ofstream(o.ready) << "ready\n";
  // 6. stay (the history lives as long as the writer) until SIGINT/SIGTERM
  sd::WaitSet waitset(participant);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  while (!waitset.shutdown() && std::chrono::steady_clock::now() < deadline)
    waitset.Wait(DDS_MSECS(500));
  std::printf("codebook-writer: %s\n", waitset.shutdown() ? "stopped by signal" : "timed out");
  return waitset.shutdown() ? 0 : 1;
}

int RunCodebookReader(const Options& o) {
  const bool expect_none = o.expect == "none";
  // 1. participant
  sd::Participant participant(o.domain);
  // 2. topic
  auto topic = sd::MakeTopic<msg::Codebook>(participant);
  // 3. subscriber in the agent's partition
  sd::Subscriber subscriber(participant, {sd::AgentPartition(o.agent)});
  // 4. reader with the LateJoiner recipe (transient-local on this side too)
  sd::Reader<msg::Codebook> reader(subscriber, topic, sd::Qos::LateJoiner());
  // 5. collect what the writer's history hands over
  const bool matched = reader.WaitForWriters(1, Seconds(expect_none ? 2.0 : 15.0));
  sd::WaitSet waitset(participant);
  waitset.Attach(reader.condition(), 1);
  sd::Samples<msg::Codebook> samples(8);
  std::map<int, std::vector<std::uint32_t>> versions;  // by bits
  int bad_codes = 0;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(expect_none ? 2 : 10);
  auto settle = std::chrono::steady_clock::time_point::max();
  while (!waitset.shutdown() && std::chrono::steady_clock::now() < std::min(deadline, settle)) {
    waitset.Wait(DDS_MSECS(100));
    while (reader.Take(samples) > 0)
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples.valid(i)) continue;
        const msg::Codebook& cb = samples[i];
        versions[cb.bits].push_back(cb.version);
        std::vector<std::uint16_t> expected;
        (void)MakeCodebook(o.agent, cb.bits, cb.version, expected);
        const auto got = sd::View(cb.codes);
        bad_codes += !(cb.run_id == kRunId && cb.agent_id == o.agent &&
                       cb.scheme == saic_msg_SCHEME_SAIC && cb.grid == 8 && cb.goal == 22 &&
                       std::equal(got.begin(), got.end(), expected.begin(), expected.end()));
      }
    // Both instances seen: wait a little longer for anything that should not come.
    if (versions.size() == 2 && settle == std::chrono::steady_clock::time_point::max())
      settle = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  }
  auto text = [](const std::vector<std::uint32_t>& v) {
    std::string s;
    for (auto x : v) {
      if (!s.empty()) s += ',';
      s += std::to_string(x);
    }
    return s.empty() ? std::string("none") : s;
  };
  std::printf(
      "codebook-reader (agent %d): matched %s; received B=2 versions [%s], B=3 versions [%s]\n",
      o.agent, matched ? "yes" : "no", text(versions[2]).c_str(), text(versions[3]).c_str());
  if (expect_none) {
    Expect(!matched, "no writer matched in another partition");
    Expect(versions[2].empty() && versions[3].empty(), "nothing received in another partition");
  } else {
    Expect(matched, "writer matched");
    Expect(versions[2] == std::vector<std::uint32_t>{static_cast<std::uint32_t>(o.versions)},
           "B=2: exactly the latest version " + std::to_string(o.versions));
    Expect(versions[3] == std::vector<std::uint32_t>{2}, "B=3: exactly the latest version 2");
    Expect(bad_codes == 0, "codebook content");
  }
  return failures == 0 ? 0 : 1;
}

// --- probe: is the default configuration loopback-only? ------------------------------------

// Users of Cyclone's default SPDP multicast group (IPv4) in /proc/net/igmp, summed over devices.
int MulticastGroupUsers() {
  std::ifstream in("/proc/net/igmp");
  std::string line;
  int users = 0;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string group;
    int n = 0;
    // Group lines start with a tab: "<group hex> <users> <timer> <reporter>"
    if (line.empty() || line[0] != '\t' || !(ls >> group >> n)) continue;
    if (group == "0100FFEF") users += n;  // the default SPDP multicast group, little-endian hex
  }
  return users;
}

struct Socket {
  std::uint8_t octets[4];
  int port;
};

// The IPv4 UDP sockets this process has open (/proc/self/fd -> /proc/self/net/udp).
std::vector<Socket> OwnUdpSockets() {
  std::set<std::string> inodes;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const auto target = std::filesystem::read_symlink(e.path(), ec).string();
    if (!ec && target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::vector<Socket> out;
  std::ifstream in("/proc/self/net/udp");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string sl, local, remote, st, queues, tr, retr, uid, timeout, inode;
    if (!(ls >> sl >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode))
      continue;
    if (!inodes.count(inode)) continue;
    const auto colon = local.find(':');
    const auto addr = static_cast<std::uint32_t>(std::stoul(local.substr(0, colon), nullptr, 16));
    Socket s{};
    for (int i = 0; i < 4; ++i) s.octets[i] = static_cast<std::uint8_t>(addr >> (8 * i));
    s.port = std::stoi(local.substr(colon + 1), nullptr, 16);
    out.push_back(s);
  }
  return out;
}

int RunProbe(const Options& o) {
  const int base = 7400 + 250 * o.domain;  // Cyclone's port numbering: PB + DG * domain
  const std::vector<int> multicast_ports = {base, base + 1};
  const char* uri = std::getenv("CYCLONEDDS_URI");
  std::printf("probe: CYCLONEDDS_URI %s; configuration: %s\n", uri ? uri : "unset",
              sd::UsesEnvironmentConfig() ? "from the environment" : "embedded loopback.xml");
  const int users_before = MulticastGroupUsers();
  // The negative control: a socket where Cyclone would put its multicast one.
  int decoy = -1;
  if (o.decoy) {
    decoy = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(base));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (decoy < 0 || bind(decoy, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      std::printf("probe: cannot bind the decoy socket to port %d\n", base);
      return 2;
    }
  }
  std::string extra;
  if (!o.pcap.empty())
    extra = "<CycloneDDS><Domain Id=\"any\"><Tracing><PacketCaptureFile>" + o.pcap +
            "</PacketCaptureFile></Tracing></Domain></CycloneDDS>";
  std::vector<Socket> sockets;
  int users_during = 0;
  std::set<std::string> peers;
  {
    // 1. participant: the default configuration (+ packet capture)
    sd::Participant participant(o.domain, {.extra_config = extra});
    // 2. announce ourselves on the status topic and wait for the other probes
    auto topic = sd::MakeTopic<msg::ProcessStatus>(participant);
    sd::Writer<msg::ProcessStatus> writer(participant, topic, sd::Qos::Status());
    sd::Reader<msg::ProcessStatus> reader(participant, topic, sd::Qos::Status());
    msg::ProcessStatus me{};
    const std::string name = "probe-" + std::to_string(getpid());
    std::snprintf(me.name, sizeof me.name, "%s", name.c_str());
    me.role = saic_msg_ROLE_CTL;
    me.pid = static_cast<std::uint32_t>(getpid());
    me.state = saic_msg_STATE_RUNNING;
    writer.Write(me);
    sd::WaitSet waitset(participant);
    waitset.Attach(reader.condition(), 1);
    sd::Samples<msg::ProcessStatus> samples(8);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
    while (static_cast<int>(peers.size()) < o.peers && !waitset.shutdown() &&
           std::chrono::steady_clock::now() < deadline) {
      waitset.Wait(DDS_MSECS(100));
      while (reader.Take(samples) > 0)
        for (std::size_t i = 0; i < samples.size(); ++i)
          if (samples.valid(i) && name != samples[i].name) peers.insert(samples[i].name);
    }
    // 3. look at our sockets and the kernel's memberships while the participant lives; let the
    //    others see us too before leaving
    sockets = OwnUdpSockets();
    users_during = MulticastGroupUsers();
    (void)writer.WaitForReaders(static_cast<std::uint32_t>(o.peers + 1), DDS_SECS(2));  // + our own
    (void)writer.WaitForAcks(DDS_SECS(2));
    waitset.Wait(DDS_MSECS(500));
  }  // 4. participant deleted: Cyclone closes the capture file
  if (decoy >= 0) close(decoy);
  std::string socket_text;
  bool multicast_socket = false, unicast_discovery = false;
  for (const auto& s : sockets) {
    socket_text += " " + std::to_string(s.octets[0]) + "." + std::to_string(s.octets[1]) + "." +
                   std::to_string(s.octets[2]) + "." + std::to_string(s.octets[3]) + ":" +
                   std::to_string(s.port);
    if ((s.octets[0] >= 224 && s.octets[0] <= 239) || s.port == base || s.port == base + 1)
      multicast_socket = true;
    // unicast discovery ports: base + 10 + 2 * participant index
    if (s.port >= base + 10 && s.port <= base + 10 + 2 * 32 && (s.port - base - 10) % 2 == 0)
      unicast_discovery = true;
  }
  std::printf("probe: found %zu of %d peers; UDP sockets:%s\n", peers.size(), o.peers,
              socket_text.c_str());
  std::printf(
      "probe: /proc/net/igmp users of the default SPDP multicast group: %d before, %d while "
      "running\n",
      users_before, users_during);
  Expect(static_cast<int>(peers.size()) >= o.peers, "discovered the other probes over unicast");
  Expect(!sockets.empty() && unicast_discovery,
         "a socket on a unicast discovery port (positive control)");
  Expect(!multicast_socket, "no socket on a multicast address or on the multicast ports " +
                                std::to_string(base) + "/" + std::to_string(base + 1));
  Expect(users_during <= users_before, "no new membership of the default SPDP multicast group");
  if (!o.pcap.empty()) {
    const auto p = saic::dds::testing::Summarize(o.pcap, multicast_ports);
    std::printf(
        "probe: pcap %d packets, %d sent, %d sent to 127.0.0.0/8, %d multicast, %d to "
        "multicast ports\n",
        p.packets, p.sent, p.sent_to_loopback, p.multicast, p.to_ports);
    Expect(p.sent_to_loopback > 0, "captured packets sent to loopback (positive control)");
    Expect(p.multicast == 0, "no packet to a multicast address");
    Expect(p.to_ports == 0, "no packet to the multicast ports");
  }
  return failures == 0 ? 0 : 1;
}

// --- Intruder --------------------------------------------------------------------------------

// DDS Security's verdict on creating an entity: the error is NOT_ALLOWED_BY_SECURITY (or, for a
// participant, any failure of its security plugins, which Cyclone reports as a plain error).
bool RefusedBySecurity(const sd::Error& e) {
  return e.code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY;
}

// A participant that is not part of the run sends samples on the per-step topics of run 1 that
// no genuine process would send: a wrong run id, a phase or tick far from any the run is in, a
// lane, cell, code, budget or action out of range, another agent's id. Without DDS Security
// every one must be dropped and counted by its readers and the run must end as if it had not
// been there (system_test.sh intruder); with it, the intruder's writers are refused or never
// matched (tests/security/security_test.sh), which this role reports.
int RunIntruder(const Options& o) {
  std::unique_ptr<sd::Participant> participant;
  try {
    participant = std::make_unique<sd::Participant>(o.domain);
  } catch (const sd::Error& e) {
    std::printf("intruder: participant refused: %s\n", e.what());
    std::printf(
        "intruder: wrote 0 bad samples, refused writers 8 of 8, at most 0 readers matched\n");
    return 0;
  }
  std::vector<std::unique_ptr<sd::Publisher>> pubs;
  std::unique_ptr<sd::Topic<msg::ObservationBatch>> obs_topic;
  std::unique_ptr<sd::Topic<msg::CodeBatch>> code_topic;
  std::unique_ptr<sd::Topic<msg::DeliveredBatch>> delivered_topic;
  std::unique_ptr<sd::Topic<msg::ActionBatch>> action_topic;
  std::vector<std::unique_ptr<sd::Writer<msg::ObservationBatch>>> obs(2);
  std::vector<std::unique_ptr<sd::Writer<msg::CodeBatch>>> codes(2);
  std::vector<std::unique_ptr<sd::Writer<msg::DeliveredBatch>>> delivered(2);
  std::vector<std::unique_ptr<sd::Writer<msg::ActionBatch>>> actions(2);
  int refused = 0;
  // Creates topic and writer of one kind in partition agent<a + 1>; counts a refusal.
  auto make = [&]<class T>(std::unique_ptr<sd::Topic<T>>& topic,
                           std::vector<std::unique_ptr<sd::Writer<T>>>& writers, int a) {
    try {
      if (!topic) topic = std::make_unique<sd::Topic<T>>(sd::MakeTopic<T>(*participant));
      writers[a] = std::make_unique<sd::Writer<T>>(*pubs[a], *topic);
    } catch (const sd::Error& e) {
      if (!RefusedBySecurity(e)) throw;
      ++refused;
      std::printf("intruder: refused: %s\n", e.what());
    }
  };
  for (int a = 0; a < 2; ++a) {
    pubs.push_back(
        std::make_unique<sd::Publisher>(*participant, std::vector{sd::AgentPartition(a + 1)}));
    make(obs_topic, obs, a);
    make(code_topic, codes, a);
    make(delivered_topic, delivered, a);
    make(action_topic, actions, a);
  }
  std::uint32_t most_matched = 0;
  auto write = [&](auto& writer, const auto& sample) {
    if (!writer) return 0;
    most_matched = std::max(most_matched, writer->matched_readers());
    writer->Write(sample);
    return 1;
  };
  sd::WaitSet waitset(*participant);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  std::uint64_t sent = 0;
  for (std::uint32_t k = 0; !waitset.shutdown() && std::chrono::steady_clock::now() < deadline;
       ++k) {
    const int a = static_cast<int>(k % 2);  // partition agent1, agent2
    const std::uint32_t phase = k % 4;
    const int kind = static_cast<int>((k / 2) % 4);
    // header: run 99 (wrong), or run 1 with a tick no step of a small run reaches
    const std::uint64_t run = kind == 0 ? 99 : 1;
    const std::uint64_t tick = kind == 0 ? 0 : 1000000000ull + k;
    std::vector<msg::ObservationLane> ol(1);
    ol[0].lane = kind == 2 ? 4000 : 0;
    ol[0].cell = kind == 3 ? 999 : 1;
    msg::ObservationBatch ob{};
    ob.run_id = run, ob.agent_id = static_cast<std::uint16_t>(a + 1), ob.phase_index = phase;
    ob.tick = kind >= 2 ? 0 : tick;  // lane/cell out of range at a plausible tick
    sd::Borrow(ob.lanes, ol);
    sent += write(obs[a], ob);
    std::vector<msg::CodeLane> cl(1);
    cl[0].lane = 0, cl[0].bits = 1, cl[0].code = 7;  // 7 does not fit in 1 bit
    msg::CodeBatch cb{};
    cb.run_id = run, cb.agent_id = static_cast<std::uint16_t>(kind == 1 ? 9 : a + 1);
    cb.phase_index = phase, cb.tick = kind >= 2 ? 0 : tick;
    sd::Borrow(cb.lanes, cl);
    sent += write(codes[a], cb);
    std::vector<msg::DeliveredLane> dl(1);
    dl[0].lane = 0, dl[0].bits = 1, dl[0].code = 0;
    msg::DeliveredBatch db{};
    db.run_id = run, db.agent_id = static_cast<std::uint16_t>(a + 1);
    db.sender_id = static_cast<std::uint16_t>(2 - a), db.phase_index = phase;
    db.tick = kind >= 2 ? 0 : tick, db.budget = 99;  // no budget is 99 bits
    sd::Borrow(db.lanes, dl);
    sent += write(delivered[a], db);
    std::vector<msg::ActionLane> al(1);
    al[0].lane = 0, al[0].action = 9;  // actions are 0..4
    msg::ActionBatch ab{};
    ab.run_id = run, ab.agent_id = static_cast<std::uint16_t>(a + 1), ab.phase_index = phase;
    ab.tick = kind >= 2 ? 0 : tick;
    sd::Borrow(ab.lanes, al);
    sent += write(actions[a], ab);
    waitset.Wait(DDS_MSECS(5));
  }
  std::printf(
      "intruder: wrote %llu bad samples, refused writers %d of 8, at most %u readers matched\n",
      static_cast<unsigned long long>(sent), refused, most_matched);
  return 0;
}

// The control-plane counterpart of RunIntruder, for the plain system test only: codebooks whose
// codes do not fit their width, Q-tables and phase summaries of phases the run never reaches
// and of the wrong shape, step results of another run, channel settings with a 99-bit budget.
// Each reader must drop and count them (the agents, the coordinator, the channel) and the run
// must end as saic-lab's. The keys are none of the run's (B = 5, phases 100.., run 2): these
// readers keep the last sample of each instance, so a sample of the run's own instance could
// displace the genuine one before it is taken (what DDS Security prevents, security/).
int RunControlIntruder(const Options& o) {
  sd::Participant participant(o.domain);
  auto codebook_topic = sd::MakeTopic<msg::Codebook>(participant);
  auto qtable_topic = sd::MakeTopic<msg::QTable>(participant);
  auto summary_topic = sd::MakeTopic<msg::PhaseSummary>(participant);
  auto result_topic = sd::MakeTopic<msg::StepResultBatch>(participant);
  auto settings_topic = sd::MakeTopic<msg::ChannelSettings>(participant);
  std::vector<std::unique_ptr<sd::Publisher>> pubs;
  std::vector<std::unique_ptr<sd::Writer<msg::Codebook>>> codebooks;
  std::vector<std::unique_ptr<sd::Writer<msg::QTable>>> qtables;
  for (int a = 1; a <= 2; ++a) {
    pubs.push_back(
        std::make_unique<sd::Publisher>(participant, std::vector{sd::AgentPartition(a)}));
    codebooks.push_back(std::make_unique<sd::Writer<msg::Codebook>>(*pubs.back(), codebook_topic));
    qtables.push_back(std::make_unique<sd::Writer<msg::QTable>>(*pubs.back(), qtable_topic));
  }
  sd::Writer<msg::PhaseSummary> summaries(participant, summary_topic);
  sd::Writer<msg::StepResultBatch> results(participant, result_topic);
  sd::Writer<msg::ChannelSettings> settings(participant, settings_topic);
  sd::WaitSet waitset(participant);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  std::uint64_t sent = 0;
  std::vector<std::uint16_t> codes(16, 99);  // 99 does not fit in 5 bits
  for (std::uint32_t k = 0; !waitset.shutdown() && std::chrono::steady_clock::now() < deadline;
       ++k) {
    const std::uint32_t phase = 100 + k % 8;
    for (int a = 0; a < 2; ++a) {
      msg::Codebook m{};
      m.run_id = 1, m.agent_id = static_cast<std::uint16_t>(a + 1);
      m.scheme = k % 2 ? saic_msg_SCHEME_PAC : saic_msg_SCHEME_SAIC, m.bits = 5;
      m.version = 1000000 + k, m.grid = 4, m.goal = 6;
      sd::Borrow(m.codes, codes);
      codebooks[static_cast<std::size_t>(a)]->Write(m);
      msg::QTable t{};
      t.run_id = 1, t.phase_index = phase, t.agent_id = static_cast<std::uint16_t>(a + 1);
      t.scheme = saic_msg_SCHEME_PAC, t.bits = 1, t.num_actions = 5, t.received_codes = 2;
      t.num_states = 7;  // not 16 cells x 2 codes, and no values
      qtables[static_cast<std::size_t>(a)]->Write(t);
      sent += 2;
    }
    msg::PhaseSummary s{};
    s.run_id = 1, s.phase_index = phase, s.agents = 3, s.cells = 16;  // the team has 2 agents
    summaries.Write(s);
    msg::StepResultBatch r{};
    r.run_id = 2, r.phase_index = phase, r.episodes_finished = ~std::uint64_t{0};
    results.Write(r);
    msg::ChannelSettings c{};
    c.version = 1000000 + k, c.budget = 99;  // the channel carries at most 30 bits
    settings.Write(c);
    sent += 3;
    waitset.Wait(DDS_MSECS(20));
  }
  std::printf("control-intruder: wrote %llu bad samples\n", static_cast<unsigned long long>(sent));
  return 0;
}

// --- DDS Security: what an identity may read and create -----------------------------------

// Calls f(std::type_identity<T>{}) for the saic topic named `name`; false when there is none.
template <class F>
bool WithTopicType(const std::string& name, F&& f) {
  auto is = [&]<class T>(std::type_identity<T> t) {
    if (name != sd::TopicSpec<T>::kName) return false;
    f(t);
    return true;
  };
  return is(std::type_identity<msg::ObservationBatch>{}) ||
         is(std::type_identity<msg::CodeBatch>{}) ||
         is(std::type_identity<msg::DeliveredBatch>{}) ||
         is(std::type_identity<msg::ActionBatch>{}) ||
         is(std::type_identity<msg::StepResultBatch>{}) ||
         is(std::type_identity<msg::PhaseControl>{}) || is(std::type_identity<msg::Codebook>{}) ||
         is(std::type_identity<msg::ChannelSettings>{}) ||
         is(std::type_identity<msg::ChannelStats>{}) ||
         is(std::type_identity<msg::ProcessStatus>{}) ||
         is(std::type_identity<msg::PhaseSummary>{}) || is(std::type_identity<msg::QTable>{}) ||
         is(std::type_identity<msg::Progress>{}) || is(std::type_identity<msg::Result>{});
}

std::vector<std::string> PartitionsOf(int agent) {
  if (agent > 0) return {sd::AgentPartition(agent)};
  return {sd::AgentPartition(1), sd::AgentPartition(2)};
}

// A reader of one topic that counts what it takes and the writers it matched.
class Ear {
 public:
  virtual ~Ear() = default;
  virtual std::uint64_t Take() = 0;
  virtual std::uint32_t Matched() const = 0;
};

template <class T>
class TypedEar : public Ear {
 public:
  TypedEar(const sd::Participant& p, const sd::Subscriber& s)
      : topic_(sd::MakeTopic<T>(p)), reader_(s, topic_) {}
  std::uint64_t Take() override {
    std::uint64_t n = 0;
    while (reader_.Take(samples_) > 0)
      for (std::size_t i = 0; i < samples_.size(); ++i) n += samples_.valid(i);
    return n;
  }
  std::uint32_t Matched() const override { return reader_.matched_writers(); }

 private:
  sd::Topic<T> topic_;
  sd::Reader<T> reader_;
  sd::Samples<T> samples_{16};
};

int RunListen(const Options& o) {
  std::printf("listen: topics");
  for (const auto& t : o.topics) std::printf(" %s", t.c_str());
  std::printf(" in %s, %.1f s\n",
              o.agent > 0 ? sd::AgentPartition(o.agent).c_str() : "agent1,agent2", o.seconds);
  // 1. participant (with whatever identity CYCLONEDDS_URI gives it)
  std::unique_ptr<sd::Participant> participant;
  try {
    participant = std::make_unique<sd::Participant>(o.domain);
  } catch (const sd::Error& e) {
    std::printf("listen: participant refused: %s\n", e.what());
    std::printf("listen: total samples 0, writers matched 0, readers refused %zu of %zu\n",
                o.topics.size(), o.topics.size());
    return 0;
  }
  // 2. a subscriber in the partitions, 3. one reader per topic (or its refusal)
  sd::Subscriber subscriber(*participant, PartitionsOf(o.agent));
  std::vector<std::unique_ptr<Ear>> ears(o.topics.size());
  std::size_t refused = 0;
  for (std::size_t k = 0; k < o.topics.size(); ++k) {
    const bool known = WithTopicType(o.topics[k], [&]<class T>(std::type_identity<T>) {
      try {
        ears[k] = std::make_unique<TypedEar<T>>(*participant, subscriber);
      } catch (const sd::Error& e) {
        if (!RefusedBySecurity(e)) throw;
        ++refused;
        std::printf("listen: %s: refused: %s\n", o.topics[k].c_str(), e.what());
      }
    });
    if (!known) {
      std::printf("listen: unknown topic %s\n", o.topics[k].c_str());
      return 2;
    }
  }
  // 4. count for --seconds
  std::vector<std::uint64_t> samples(ears.size(), 0);
  std::vector<std::uint32_t> matched(ears.size(), 0);
  sd::WaitSet waitset(*participant);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
  while (!waitset.shutdown() && std::chrono::steady_clock::now() < deadline) {
    waitset.Wait(DDS_MSECS(50));
    for (std::size_t k = 0; k < ears.size(); ++k)
      if (ears[k]) {
        samples[k] += ears[k]->Take();
        matched[k] = std::max(matched[k], ears[k]->Matched());
      }
  }
  std::uint64_t total = 0;
  std::uint32_t total_matched = 0;
  for (std::size_t k = 0; k < ears.size(); ++k) {
    if (!ears[k]) continue;
    std::printf("listen: %s: %llu samples, at most %u writers matched\n", o.topics[k].c_str(),
                static_cast<unsigned long long>(samples[k]), matched[k]);
    total += samples[k];
    total_matched += matched[k];
  }
  std::printf("listen: total samples %llu, writers matched %u, readers refused %zu of %zu\n",
              static_cast<unsigned long long>(total), total_matched, refused, o.topics.size());
  return 0;
}

int RunAccess(const Options& o) {
  const bool write = o.access == "write";
  const std::string where =
      o.agent > 0 ? "partition " + sd::AgentPartition(o.agent) : "the default partition";
  const std::vector<std::string> partitions =
      o.agent > 0 ? std::vector{sd::AgentPartition(o.agent)} : std::vector<std::string>{};
  try {
    // 1. participant, 2. topic, 3. publisher or subscriber, 4. the writer or reader
    sd::Participant participant(o.domain);
    const bool known = WithTopicType(o.topic, [&]<class T>(std::type_identity<T>) {
      auto topic = sd::MakeTopic<T>(participant);
      if (write) {
        sd::Publisher publisher(participant, partitions);
        sd::Writer<T> writer(publisher, topic);
      } else {
        sd::Subscriber subscriber(participant, partitions);
        sd::Reader<T> reader(subscriber, topic);
      }
    });
    if (!known) {
      std::printf("access: unknown topic %s\n", o.topic.c_str());
      return 2;
    }
  } catch (const sd::Error& e) {
    if (!RefusedBySecurity(e)) throw;
    std::printf("access: %s %s in %s: refused (%s)\n", o.access.c_str(), o.topic.c_str(),
                where.c_str(), e.what());
    return 3;
  }
  std::printf("access: %s %s in %s: allowed\n", o.access.c_str(), o.topic.c_str(), where.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"saic_dds_peer: one side of a multi-process DDS test"};
  app.add_option("--role", o.role,
                 "writer|reader|codebook-writer|codebook-reader|probe|intruder|control-intruder|"
                 "flood|listen|access")
      ->required()
      ->check(CLI::IsMember({"writer", "reader", "codebook-writer", "codebook-reader", "probe",
                             "intruder", "control-intruder", "flood", "listen", "access"}));
  app.add_option("--domain", o.domain, "DDS domain id (tests use 10..200)")
      ->required()
      ->check(CLI::Range(0, 230));
  app.add_option("--samples", o.samples, "ObservationBatch samples to exchange")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--lanes", o.lanes, "lanes per sample")
      ->check(CLI::Range(1, saic::msg::kMaxLaneEntries));
  app.add_option("--agent", o.agent,
                 "agent id (partition agent<id>); listen, access: 0 for both agents' partitions "
                 "(listen) or the default partition (access)")
      ->check(CLI::Range(0, 64));
  app.add_option("--versions", o.versions, "codebook versions to publish")
      ->check(CLI::Range(1, 1000));
  app.add_option("--seconds", o.seconds, "how long to wait at most");
  app.add_option("--expect", o.expect, "codebook-reader: latest|none")
      ->check(CLI::IsMember({"latest", "none"}));
  app.add_option("--ready", o.ready, "codebook-writer: file to create once published");
  app.add_option("--pcap", o.pcap, "probe: let Cyclone capture the traffic to this file");
  app.add_option("--agents", o.agents, "flood: the team's size")->check(CLI::Range(2, 4));
  app.add_option("--peers", o.peers, "probe: other probes to wait for");
  app.add_flag("--decoy", o.decoy,
               "probe: also bind a UDP socket to 127.0.0.1 on the multicast discovery port (no "
               "traffic), so the socket check must fail: the test's negative control");
  app.add_option("--topics", o.topics, "listen: the topics to read")->delimiter(',');
  app.add_option("--topic", o.topic, "access: the topic");
  app.add_option("--access", o.access, "access: read|write")
      ->check(CLI::IsMember({"read", "write"}));
  CLI11_PARSE(app, argc, argv);
  if (o.agent == 0 && o.role != "listen" && o.role != "access") {
    std::printf("saic_dds_peer: --agent 0 is for the listen and access roles\n");
    return 2;
  }

  std::printf("saic_dds_peer: role %s, domain %d, samples %d, lanes %d, agent %d, pid %d\n",
              o.role.c_str(), o.domain, o.samples, o.lanes, o.agent, static_cast<int>(getpid()));
  std::fflush(stdout);
  sd::ShutdownSignal::Install();
  try {
    int rc = 2;
    if (o.role == "writer")
      rc = RunWriter(o);
    else if (o.role == "reader")
      rc = RunReader(o);
    else if (o.role == "codebook-writer")
      rc = RunCodebookWriter(o);
    else if (o.role == "codebook-reader")
      rc = RunCodebookReader(o);
    else if (o.role == "probe")
      rc = RunProbe(o);
    else if (o.role == "intruder")
      rc = RunIntruder(o);
    else if (o.role == "control-intruder")
      rc = RunControlIntruder(o);
    else if (o.role == "flood")
      rc = saic::test::RunFlood(o.domain, o.agents, o.seconds);
    else if (o.role == "listen")
      rc = RunListen(o);
    else if (o.role == "access")
      rc = RunAccess(o);
    std::printf("saic_dds_peer %s: %s\n", o.role.c_str(),
                rc == 0   ? "ok"
                : rc == 3 ? "refused"
                          : "FAILED");
    return rc;
  } catch (const std::exception& e) {
    std::printf("saic_dds_peer %s: error: %s\n", o.role.c_str(), e.what());
    return 2;
  }
}
