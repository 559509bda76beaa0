// Writes the seed corpora of the wire fuzzers (fuzz/corpus/wire_*/) in wire_codec.h's byte
// format: for every topic type, samples as the processes write them (a 4x4 run, 4 lanes,
// K = 100, run 42, phase 2, tick 7, read by agent 1, as in tests/dds/validate_test.cc) and a few
// that a reader must reject; and the checkpoint seeds (fuzz/corpus/checkpoint_file/,
// run_state_file/): the checkpoints of every process of checkpoint_case.h's phase and run
// states of each kind. Run: saic_fuzz_seeds fuzz/corpus
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "checkpoint_case.h"
#include "saic/dds/sequence.h"
#include "wire_codec.h"

namespace saic::fuzz {
namespace {

namespace fs = std::filesystem;
using dds::Borrow;

fs::path out_root;

template <class T>
void Save(const std::string& topic, const std::string& name, const ContextBytes& ctx, T& sample,
          auto&&... companions) {
  ByteWriter w;
  ContextBytes c = ctx;
  Fields(w, c);
  Fields(w, sample);
  (Fields(w, companions), ...);
  const fs::path dir = out_root / ("wire_" + topic);
  fs::create_directories(dir);
  std::ofstream out(dir / (name + ".bin"), std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(w.bytes.data()),
            static_cast<std::streamsize>(w.bytes.size()));
}

// The unit tests' context: every header field matched, 4 lanes, 4x4, K = 100, tick 7 exactly.
ContextBytes Ctx() {
  ContextBytes c;
  c.match = kMatchRun | kMatchPhase | kMatchTick | kMatchAgent;
  c.run_id = 42;
  c.phase_index = 2;
  c.agent_id = 1;
  c.lanes = 3;  // L = 4
  c.grid = 2;   // N = 4
  c.episodes = 100;
  c.first_tick = 7;
  c.version = 1;
  c.scheme = saic_msg_SCHEME_SAIC;
  c.bits = 1;
  c.goal = 5;  // goal 6
  return c;
}

msg::ObservationLane Obs(std::uint16_t lane, std::uint16_t cell, std::uint32_t episode = 3) {
  msg::ObservationLane o{};
  o.lane = lane;
  o.cell = cell;
  o.episode = episode;
  o.step = 5;
  return o;
}

// Lane 0 current with an outcome, lane 1 a truncated episode's final observation then its next
// episode, lane 2 idle with the stuck outcome, lane 3 current.
std::vector<msg::ObservationLane> ObsLanes() {
  std::vector<msg::ObservationLane> l{Obs(0, 1), Obs(1, 16), Obs(1, 4, 9), {}, Obs(3, 7)};
  l[0].pending = true, l[0].reward = 1.0, l[0].terminated = true;
  l[1].final_observation = true;
  l[2].pending = true, l[2].truncated = true;
  l[3].lane = 2, l[3].idle = true, l[3].pending = true, l[3].stuck = true;
  return l;
}

template <class Batch, class Lane>
Owned<Batch, Lane> Batch4(std::vector<Lane> lanes) {
  Owned<Batch, Lane> o;
  o.elements = std::move(lanes);
  o.sample.run_id = 42;
  if constexpr (requires { o.sample.agent_id; }) o.sample.agent_id = 1;
  o.sample.phase_index = 2;
  o.sample.tick = 7;
  Borrow(o.sample.lanes, o.elements);
  return o;
}

void Observations() {
  auto own = Batch4<msg::ObservationBatch>(ObsLanes());
  auto partner = Batch4<msg::ObservationBatch>(ObsLanes());
  for (auto& o : partner.elements)
    if (!o.idle) o.cell = static_cast<std::uint16_t>(17 - o.cell);
  Borrow(partner.sample.lanes, partner.elements);
  Save("observations", "joint", Ctx(), own, partner);
  auto bad = Batch4<msg::ObservationBatch>(ObsLanes());
  bad.elements[4].lane = 4;  // lane out of range
  Borrow(bad.sample.lanes, bad.elements);
  Save("observations", "lane_out_of_range", Ctx(), bad, partner);
  auto nan = Batch4<msg::ObservationBatch>(ObsLanes());
  nan.elements[0].reward = std::numeric_limits<double>::quiet_NaN();
  Borrow(nan.sample.lanes, nan.elements);
  ContextBytes any = Ctx();
  any.agent_id = 0;
  any.match &= static_cast<std::uint8_t>(~kMatchAgent);
  Save("observations", "nan_reward", any, nan, own);
  auto empty = Batch4<msg::ObservationBatch>(std::vector<msg::ObservationLane>{});
  Save("observations", "empty", Ctx(), empty, empty);
}

void Codes() {
  std::vector<msg::CodeLane> l(4);
  const std::uint16_t lane[] = {0, 1, 1, 3}, code[] = {3, 0, 1, 2};
  for (std::size_t k = 0; k < l.size(); ++k) l[k] = {3, 5, lane[k], code[k], 2, k == 1};
  ContextBytes ch = Ctx();  // the channel: any agent, any tick
  ch.agent_id = 0;
  ch.match = kMatchRun | kMatchPhase;
  ch.ahead = 255;
  auto b = Batch4<msg::CodeBatch>(l);
  auto more = Batch4<msg::CodeBatch>(l);
  Save("codes", "channel", ch, b, more);
  auto wide = Batch4<msg::CodeBatch>(l);
  wide.elements[0].bits = 17;
  Borrow(wide.sample.lanes, wide.elements);
  Save("codes", "too_wide", ch, wide, more);
}

void Delivered() {
  std::vector<msg::DeliveredLane> l(4);
  const std::uint16_t lane[] = {0, 1, 1, 3};
  for (std::size_t k = 0; k < l.size(); ++k) {
    l[k] = {};
    l[k].episode = k == 2 ? 9 : 3;
    l[k].step = 5;
    l[k].lane = lane[k];
    l[k].code = static_cast<std::uint16_t>(k % 2);
    l[k].bits = 1;
    l[k].truncated = true;
    l[k].final_observation = k == 1;
  }
  l[3].erased = true, l[3].code = 0;
  auto d = Batch4<msg::DeliveredBatch>(l);
  d.sample.sender_id = 2;
  d.sample.budget = 1;
  d.sample.settings_version = 1;
  auto own = Batch4<msg::ObservationBatch>(ObsLanes());
  Save("delivered", "agent1", Ctx(), d, own);
  d.elements[0].flipped = 2;  // more bits flipped than carried
  Borrow(d.sample.lanes, d.elements);
  Save("delivered", "flipped", Ctx(), d, own);
  d.elements[0].flipped = 0;  // budgets per sender: sender 2's is the batch's
  Borrow(d.sample.lanes, d.elements);
  d.budgets = {2, 1};
  Borrow(d.sample.sender_budgets, d.budgets);
  Save("delivered", "per_sender", Ctx(), d, own);
}

void Actions() {
  std::vector<msg::ActionLane> l{{3, 5, 0, 0}, {9, 5, 1, 4}, {3, 5, 3, 2}};
  ContextBytes env = Ctx();
  env.agent_id = 0;
  env.match &= static_cast<std::uint8_t>(~kMatchAgent);
  auto a = Batch4<msg::ActionBatch>(l);
  a.sample.agent_id = 2;
  auto obs = Batch4<msg::ObservationBatch>(ObsLanes());
  Save("actions", "environment", env, a, obs);
  a.elements[1].action = 5;
  Borrow(a.sample.lanes, a.elements);
  Save("actions", "action_out_of_range", env, a, obs);
}

void StepResults() {
  std::vector<msg::StepResultLane> l(2);
  l[0] = {};
  l[0].reward = 10.0, l[0].episode_return = 7.29, l[0].terminated = true, l[0].done = true;
  l[1] = {};
  l[1].lane = 2, l[1].stuck = true, l[1].done = true;
  auto r = Batch4<msg::StepResultBatch>(l);
  r.sample.episodes_finished = 100;
  ContextBytes c = Ctx();
  c.ahead = 255;
  Save("step_results", "end_of_phase", c, r);
}

void PhaseControl() {
  Owned<msg::PhaseControl, std::uint8_t> o;
  msg::PhaseControl& p = o.sample;
  p.run_id = 42;
  p.phase_index = 3;
  p.kind = saic_msg_PHASE_DECENTRALIZED;
  p.scheme = saic_msg_SCHEME_PAC;
  p.bits = 1;
  p.episodes = 200000;
  p.lanes = 64;
  p.seed = 1;
  p.purpose = 0x9e3779b97f4a7c15ull;
  std::strcpy(p.config, "best");
  p.checkpoint_every = 20000;
  ContextBytes c = Ctx();
  c.flags = 1;  // a phase was accepted before: phase 2
  c.lanes = 4095;
  Save("phase_control", "decentralized", c, o);
  p.phase_index = 4;  // the same phase handed out again after a restart, from a checkpoint
  p.first_tick = 60000;
  Save("phase_control", "resumed", c, o);
  p.first_tick = 0;  // a combination with a width per sender, of a team of three
  p.bits = 2;
  o.elements = {2, 1, 2};
  Borrow(p.widths, o.elements);
  c.flags = 1 | (2u << 1);
  Save("phase_control", "widths", c, o);
  Owned<msg::PhaseControl, std::uint8_t> done;
  done.sample.run_id = 42;
  done.sample.phase_index = 9;
  done.sample.kind = saic_msg_PHASE_DONE;
  Save("phase_control", "done", c, done);
}

void Codebook() {
  std::vector<std::uint16_t> codes(16, 1);
  codes[5] = 0;
  Owned<msg::Codebook, std::uint16_t> m;
  m.elements = codes;
  m.sample.run_id = 42;
  m.sample.agent_id = 1;
  m.sample.scheme = saic_msg_SCHEME_SAIC;
  m.sample.bits = 1;
  m.sample.version = 2;
  m.sample.grid = 4;
  m.sample.goal = 6;
  Borrow(m.sample.codes, m.elements);
  ContextBytes c = Ctx();
  c.match = kMatchRun | kMatchAgent | kMatchScheme | kMatchBits | kMatchGrid;
  Save("codebook", "saic_b1", c, m);
  c.match = 0;     // from the context alone: the same run, agent, scheme, B, grid and goal
  c.agent_id = 0;  // agent 1 + 0 % 2
  Save("codebook", "from_context", c, m);
  // An agent's rate set: any scheme and B, version 1 held of the context's instance only.
  c = Ctx();
  c.match = kMatchRun | kMatchAgent;
  c.bits = 2;  // held: SAIC B = 2; the sample is B = 1
  c.flags = 4 | 8 | 32;
  Save("codebook", "rate_set", c, m);
  // saic-ctl codebook show: any run, scheme, B and grid.
  c.run_id = 0;
  c.match = kMatchAgent;
  c.flags = 4 | 8 | 16;
  Save("codebook", "watcher", c, m);
}

void ChannelSettings() {
  Owned<msg::ChannelSettings, std::uint16_t> o;
  msg::ChannelSettings& s = o.sample;
  s.version = 3;
  s.budget = 1;
  s.erasure = 0.25;
  s.flip = 0.1;
  ContextBytes c = Ctx();
  c.version = 2;
  Save("channel_settings", "set_bits_1", c, o);
  s.flip = -0.0;
  s.erasure = 1.0;
  Save("channel_settings", "edges", c, o);
  o.elements = {2, 1, 2};  // saic-ctl channel set --agent 2 --bits 1 in a team of three
  Borrow(s.sender_budgets, o.elements);
  c.flags = 2 << 1;
  Save("channel_settings", "per_sender", c, o);
}

void ChannelStats() {
  Owned<msg::ChannelStats, std::uint16_t> o;
  msg::ChannelStats& s = o.sample;
  s.run_id = 42;
  s.phase_index = 2;
  s.tick = 1000;
  s.settings_version = 3;
  s.settings_tick = 500;
  s.budget = 2;
  s.erasure = 0.25;
  s.flip = 0.1;
  s.messages = 100;
  s.bits = 150;
  s.truncated = 10;
  s.erased = 25;
  s.flipped_bits = 15;
  s.messages_per_s = 28000.0;
  s.bits_per_s = 42000.0;
  o.elements = {2, 2};  // the channel names every sender's budget
  Borrow(s.sender_budgets, o.elements);
  Save("channel_stats", "running", Ctx(), o);
  o.elements = {2, 1, 2};
  Borrow(s.sender_budgets, o.elements);
  s.budget = 1;
  Save("channel_stats", "per_sender", Ctx(), o);
}

void ProcessStatus() {
  msg::ProcessStatus s{};
  std::strcpy(s.name, "agent1");
  s.role = saic_msg_ROLE_AGENT;
  s.agent_id = 1;
  s.pid = 4242;
  s.run_id = 42;
  s.phase_index = 2;
  s.kind = saic_msg_PHASE_DECENTRALIZED;
  s.episode = 1234;
  s.ticks_per_s = 4580.0;
  s.state = saic_msg_STATE_RUNNING;
  s.incarnation = 0x5eed5eed12345678ull;
  s.control_index = 2;
  s.has_checkpoint = true;
  s.checkpoint_purpose = 0x9e3779b97f4a7c15ull;
  s.checkpoint_tick = 20000;
  s.bits = 2;
  s.drops[static_cast<int>(dds::Reason::kStale)] = 58;
  s.drops[static_cast<int>(dds::Reason::kWrongPhase)] = 3;
  Save("process_status", "agent1", Ctx(), s);
  msg::ProcessStatus f{};
  std::strcpy(f.name, "environment");
  f.role = saic_msg_ROLE_ENVIRONMENT;
  f.state = saic_msg_STATE_FAILED;
  std::strcpy(f.detail, "actions of tick 7: no sample within 10 s");
  Save("process_status", "failed", Ctx(), f);
}

void Progress() {
  msg::Progress p{};
  p.run_id = 42;
  p.phase_index = 2;
  p.kind = saic_msg_PHASE_DECENTRALIZED;
  p.scheme = saic_msg_SCHEME_PAC;
  p.bits = 1;
  p.episodes = 20000;
  p.episodes_done = 1200;
  p.tick = 9000;
  p.lane_steps = 140000;
  p.window_s = 0.25;
  p.window_episodes = 80;
  p.window_mean_return = 4.3;
  p.lane_steps_per_s = 310000.0;
  Save("progress", "decentralized", Ctx(), p);
  p.window_episodes = 0;  // a window in which no episode ended
  p.window_mean_return = 0.0;
  p.episodes_done = p.episodes;
  Save("progress", "end", Ctx(), p);
}

void Result() {
  msg::Result r{};
  r.run_id = 42;
  r.scheme = saic_msg_SCHEME_SAIC;
  r.bits = 2;
  r.objective = 4.5;
  r.optimum = 5.0;
  r.normalized = r.objective / r.optimum;
  r.is_run_result = true;
  Save("result", "saic_b2", Ctx(), r);
  r.scheme = saic_msg_SCHEME_CENTRALIZED;
  r.bits = 0;
  r.objective = r.optimum;
  r.normalized = 1.0;
  r.is_run_result = false;
  Save("result", "centralized", Ctx(), r);
}

void PhaseSummary() {
  Owned<msg::PhaseSummary, double> m;
  m.elements.assign(2 * 16, 0.0);
  for (std::size_t k = 0; k < m.elements.size(); ++k) m.elements[k] = static_cast<double>(k % 7);
  m.sample.run_id = 42;
  m.sample.phase_index = 2;
  m.sample.ticks = 912;
  m.sample.lane_steps = 3480;
  m.sample.episodes = 100;
  m.sample.stuck_episodes = 4;
  m.sample.truncated_episodes = 11;
  m.sample.visit_tail_fraction = 0.15;
  m.sample.agents = 2;
  m.sample.cells = 16;
  Borrow(m.sample.visits, m.elements);
  Save("phase_summary", "end_of_phase", Ctx(), m);
}

void QTable() {
  OwnedQTable t;
  t.q.assign(16 * 2 * 5, 0.0);
  t.visits.assign(t.q.size(), 0.0);
  for (std::size_t k = 0; k < t.q.size(); ++k) {
    t.q[k] = 10.0 * std::pow(0.9, static_cast<double>(k % 6));
    t.visits[k] = static_cast<double>(k % 13);
  }
  t.sample.run_id = 42;
  t.sample.phase_index = 2;
  t.sample.agent_id = 2;
  t.sample.scheme = saic_msg_SCHEME_PAC;
  t.sample.bits = 1;
  t.sample.num_states = 32;
  t.sample.num_actions = 5;
  t.sample.received_codes = 2;
  Borrow(t.sample.q, t.q);
  Borrow(t.sample.visits, t.visits);
  ContextBytes c = Ctx();
  c.match = kMatchRun | kMatchPhase | kMatchAgent | kMatchScheme | kMatchBits | kMatchGrid;
  Save("qtable", "pac_agent2", c, t);
}

void SaveMessage(const std::string& kind, const std::string& name,
                 const google::protobuf::Message& m) {
  const fs::path dir = out_root / kind;
  fs::create_directories(dir);
  std::string bytes;
  m.SerializeToString(&bytes);
  std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
  out << bytes;
}

void Checkpoints() {
  for (auto& [who, c] : CaseCheckpoints()) {
    c.set_format_version(kCheckpointFormat);
    c.set_process(who);
    c.set_run_id(kRun.run_id);
    c.set_seed(kRun.seed);
    c.set_config(kRun.config);
    SaveMessage("checkpoint_file", who + ".ckpt", c);
  }
  const Rendezvous env = CaseEnv();
  auto stamped = [] {
    pb::RunState s;
    s.set_format_version(kCheckpointFormat);
    s.set_process("agent1");  // the fuzzer reads as agent1; CheckRunState checks every part
    s.set_run_id(kRun.run_id);
    s.set_seed(kRun.seed);
    s.set_config(kRun.config);
    return s;
  };
  pb::RunState agent = stamped();
  for (int bits : {1, 2}) {
    auto* p = agent.add_policies();
    p->set_bits(static_cast<unsigned>(bits));
    for (int x = 0; x < env.num_cells(); ++x) p->add_code(static_cast<unsigned>(x % (1 << bits)));
    p->set_received_codes(1u << bits);
    for (int k = 0; k < env.num_cells() << bits; ++k) p->add_action(static_cast<unsigned>(k % 5));
  }
  SaveMessage("run_state_file", "agent.pb", agent);
  pb::RunState channel = stamped();
  channel.set_settings_version(3);
  channel.set_budget(1);
  channel.set_erasure(0.25);
  channel.set_flip(0.1);
  SaveMessage("run_state_file", "channel.pb", channel);
  pb::RunState coordinator = stamped();
  coordinator.set_next_index(4);
  auto* d = coordinator.add_done();
  d->set_purpose(kPurpose);
  d->set_lane_steps(1234);
  for (int k = 0; k < 2 * env.num_cells(); ++k) d->add_visits(static_cast<double>(k % 5));
  for (unsigned agent_id : {1u, 2u}) {
    auto* t = d->add_tables();
    t->set_agent(agent_id);
    t->set_received_codes(2);
    for (int k = 0; k < env.num_cells() * 2 * 5; ++k) {
      t->add_q(10.0 * std::pow(0.9, k % 6));
      t->add_visits(static_cast<double>(k % 13));
    }
  }
  SaveMessage("run_state_file", "coordinator.pb", coordinator);
}

}  // namespace
}  // namespace saic::fuzz

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR (e.g. fuzz/corpus)\n", argv[0]);
    return 2;
  }
  saic::fuzz::out_root = argv[1];
  using namespace saic::fuzz;
  Observations();
  Codes();
  Delivered();
  Actions();
  StepResults();
  PhaseControl();
  Codebook();
  ChannelSettings();
  ChannelStats();
  ProcessStatus();
  Progress();
  Result();
  PhaseSummary();
  QTable();
  Checkpoints();
  return 0;
}
