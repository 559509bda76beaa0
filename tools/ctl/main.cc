// saic-ctl: look at a running saic system and steer its channel.
//   saic-ctl [--domain D] status                 every process: state, width, drops; progress
//   saic-ctl [--domain D] results                the coordinator's results: J, J* per scheme, B
//   saic-ctl [--domain D] topics                 the topics on the domain (discovery)
//   saic-ctl [--domain D] echo TOPIC [--agent I] [--count N] [--seconds S]   samples as text
//   saic-ctl [--domain D] codebook show --agent I                the agent's codebook map
//   saic-ctl [--domain D] channel set [--agent I] --bits C [--erasure P] [--flip P]
//                                                   new channel settings (--agent: sender I's
//                                                   budget only, the others' kept)
//   saic-ctl [--domain D] channel show                              what the channel applies
// It reads, and writes nothing but the channel settings (`channel set`); it uses the project's
// loopback configuration like every saic process. What it reads is checked with the validators
// of saic/dds/validate.h: a status, progress, result, codebook or statistics sample that fails
// is dropped (logged).
// --timeout-s S (5): how long `channel set` and `channel show` wait for the channel. Exit codes
// (saic/dds/process_main.h): 0 ok, 2 bad input, 3 nothing came in the time asked (no process,
// topic, sample or channel), 130 a signal, 1 anything else.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <thread>
#include <tuple>

#include "saic/codebook.h"
#include "saic/dds/discovery.h"
#include "saic/dds/node.h"
#include "saic/dds/process_main.h"
#include "saic/dds/sequence.h"

namespace {

using namespace saic::dds;
namespace msg = saic::msg;
using Ms = std::chrono::milliseconds;

const char* KindName(int k) { return saic::dds::PhaseKindName(k); }

// What saic-ctl refuses of what it reads (no status of its own: logged only).
DropLog& Drops() {
  static DropLog drops("saic-ctl");
  return drops;
}

// Takes samples of T for `seconds` (or until `count`), printing each with `print` (only those
// `keep` accepts, if given).
template <class T>
int Echo(const Participant& p, const std::vector<std::string>& partitions, int count,
         double seconds, void (*print)(const T&), bool monitor = false,
         const std::function<bool(const T&)>& keep = {}) {
  Topic<T> topic = MakeTopic<T>(p);
  Subscriber sub(p, partitions);
  // Per-step topics are watched best-effort (Monitor) so that a watcher never slows the run;
  // the durable ones keep their recipe, so their latest sample arrives at once.
  Inbox<T> inbox = monitor ? Inbox<T>(p, sub, topic, Qos::Monitor()) : Inbox<T>(p, sub, topic);
  int seen = 0;
  try {
    inbox.Pump(
        [&](const T& s) {
          if (keep && !keep(s)) return;
          if (count == 0 || seen < count) print(s);
          ++seen;
        },
        [&] { return count > 0 && seen >= count; }, Ms(static_cast<long>(seconds * 1000)),
        "samples");
  } catch (const Timeout&) {
  }
  std::fflush(stdout);
  return seen > 0 ? kExitOk : kExitPeer;  // nothing came within the time
}

void PrintPhase(const msg::PhaseControl& c) {
  std::printf(
      "phase_control run %llu phase %u kind %s scheme %d bits %u episodes %llu lanes %u "
      "seed %llu config %s\n",
      static_cast<unsigned long long>(c.run_id), c.phase_index, KindName(c.kind), c.scheme, c.bits,
      static_cast<unsigned long long>(c.episodes), c.lanes, static_cast<unsigned long long>(c.seed),
      c.config);
}

// "wrong_phase=3,stale=1" (one word, for a table column; "-" without drops).
std::string DropsOf(const msg::ProcessStatus& s) {
  std::string out;
  for (int r = 1; r < kNumReasons; ++r)
    if (s.drops[r] > 0)
      out += (out.empty() ? "" : ",") + std::string(ReasonName(static_cast<Reason>(r))) + "=" +
             std::to_string(s.drops[r]);
  return out.empty() ? "-" : out;
}
void PrintProgress(const msg::Progress& p) {
  std::printf(
      "progress run %llu phase %u kind %s scheme %s bits %u episodes_done %llu of %llu tick %llu "
      "lane_steps %llu window %.3f s: ended %u mean_return %.4f lane_steps_per_s %.0f\n",
      static_cast<unsigned long long>(p.run_id), p.phase_index, KindName(p.kind),
      saic::SchemeName(FromWire(p.scheme)).c_str(), p.bits,
      static_cast<unsigned long long>(p.episodes_done), static_cast<unsigned long long>(p.episodes),
      static_cast<unsigned long long>(p.tick), static_cast<unsigned long long>(p.lane_steps),
      p.window_s, p.window_episodes, p.window_mean_return, p.lane_steps_per_s);
}
void PrintEvaluated(const msg::Result& r) {
  std::printf("result run %llu scheme %s bits %u objective %.9f optimum %.9f normalized %.6f%s\n",
              static_cast<unsigned long long>(r.run_id),
              saic::SchemeName(FromWire(r.scheme)).c_str(), r.bits, r.objective, r.optimum,
              r.normalized, r.is_run_result ? " (the run's result)" : "");
}

void PrintResult(const msg::StepResultBatch& b) {
  std::printf("step_result run %llu phase %u tick %llu episodes_finished %llu lanes %u\n",
              static_cast<unsigned long long>(b.run_id), b.phase_index,
              static_cast<unsigned long long>(b.tick),
              static_cast<unsigned long long>(b.episodes_finished), b.lanes._length);
}
void PrintObservation(const msg::ObservationBatch& b) {
  std::printf("observation run %llu agent %u phase %u tick %llu:",
              static_cast<unsigned long long>(b.run_id), b.agent_id, b.phase_index,
              static_cast<unsigned long long>(b.tick));
  for (const auto& o : View(b.lanes))
    std::printf(" [lane %u ep %u step %u cell %u%s%s]", o.lane, o.episode, o.step, o.cell,
                o.pending ? " pending" : "", o.idle ? " idle" : "");
  std::printf("\n");
}
// "2,1,2" when the senders' budgets differ; "" when they are one budget (or none is named).
std::string Uneven(std::span<const std::uint16_t> budgets) {
  if (std::all_of(budgets.begin(), budgets.end(), [&](auto c) { return c == budgets[0]; }))
    return "";
  std::string text;
  for (std::size_t j = 0; j < budgets.size(); ++j)
    text.append(j == 0 ? "" : ",").append(std::to_string(budgets[j]));
  return text;
}
// " (per sender 2,1,2)", or "" for one budget.
std::string PerSender(std::span<const std::uint16_t> budgets) {
  const std::string u = Uneven(budgets);
  return u.empty() ? "" : " (per sender " + u + ")";
}

void PrintCode(const msg::CodeBatch& b) {
  std::printf(
      "code run %llu agent %u phase %u tick %llu:", static_cast<unsigned long long>(b.run_id),
      b.agent_id, b.phase_index, static_cast<unsigned long long>(b.tick));
  for (const auto& c : View(b.lanes))
    std::printf(" [lane %u code %u/%u bits]", c.lane, c.code, c.bits);
  std::printf("\n");
}
void PrintDelivered(const msg::DeliveredBatch& b) {
  std::printf("delivered run %llu to agent %u from %u phase %u tick %llu budget %u%s:",
              static_cast<unsigned long long>(b.run_id), b.agent_id, b.sender_id, b.phase_index,
              static_cast<unsigned long long>(b.tick), b.budget,
              PerSender(View(b.sender_budgets)).c_str());
  for (const auto& d : View(b.lanes))
    std::printf(" [lane %u code %u/%u bits%s%s]", d.lane, d.code, d.bits,
                d.truncated ? " truncated" : "", d.erased ? " erased" : "");
  std::printf("\n");
}
void PrintAction(const msg::ActionBatch& b) {
  std::printf(
      "action run %llu agent %u phase %u tick %llu:", static_cast<unsigned long long>(b.run_id),
      b.agent_id, b.phase_index, static_cast<unsigned long long>(b.tick));
  for (const auto& a : View(b.lanes)) std::printf(" [lane %u action %u]", a.lane, a.action);
  std::printf("\n");
}
void PrintSummary(const msg::PhaseSummary& m) {
  const auto v = View(m.visits);
  std::printf(
      "phase summary run %llu phase %u: %llu ticks, %llu lane-steps, %llu episodes "
      "(%llu stuck, %llu truncated); visits over the last %.0f%% of episodes:",
      static_cast<unsigned long long>(m.run_id), m.phase_index,
      static_cast<unsigned long long>(m.ticks), static_cast<unsigned long long>(m.lane_steps),
      static_cast<unsigned long long>(m.episodes),
      static_cast<unsigned long long>(m.stuck_episodes),
      static_cast<unsigned long long>(m.truncated_episodes), 100 * m.visit_tail_fraction);
  for (std::size_t a = 0; m.cells > 0 && (a + 1) * m.cells <= v.size(); ++a) {
    double total = 0;
    for (std::size_t c = 0; c < m.cells; ++c) total += v[a * m.cells + c];
    std::printf(" agent %zu %.0f", a + 1, total);
  }
  std::printf("\n");
}
void PrintQTable(const msg::QTable& t) {
  const auto q = View(t.q), visits = View(t.visits);
  double max = q.empty() ? 0.0 : q[0], seen = 0;
  for (double x : q) max = std::max(max, x);
  for (double x : visits) seen += x > 0 ? 1 : 0;
  std::printf(
      "qtable run %llu phase %u agent %u scheme %d bits %u: %u states x %u actions "
      "(%u partner codes), %zu values, max Q %.4f, %.0f of %zu entries visited\n",
      static_cast<unsigned long long>(t.run_id), t.phase_index, t.agent_id, t.scheme, t.bits,
      t.num_states, t.num_actions, t.received_codes, q.size(), max, seen, visits.size());
}
void PrintStatus(const msg::ProcessStatus& s) {
  std::printf(
      "process_status %s role %s agent %u pid %u run %llu phase %u state %s bits %u drops %s "
      "%s\n",
      s.name, RoleName(s.role), s.agent_id, s.pid, static_cast<unsigned long long>(s.run_id),
      s.phase_index, StateName(s.state), s.bits, DropsOf(s).c_str(), s.detail);
}

// Any run's, scheme's, width's and grid's codebook of `agent` (saic-ctl has no config).
CodebookContext AnyCodebookOf(int agent) {
  CodebookContext ctx;
  ctx.agent_id = agent;
  return ctx;
}

void PrintCodebook(const msg::Codebook& m) {
  std::printf("codebook run %llu agent %u scheme %d bits %u version %u grid %u goal %u\n",
              static_cast<unsigned long long>(m.run_id), m.agent_id, m.scheme, m.bits, m.version,
              m.grid, m.goal);
  // (echo prints every sample; the map only of a valid one)
  if (const Verdict v = ValidateCodebook(m, AnyCodebookOf(m.agent_id)); !v.ok()) {
    std::printf("(invalid codebook: %s)\n", v.text.c_str());
    return;
  }
  saic::EnvironmentParams ep;
  ep.grid = m.grid;
  ep.goal = m.goal;
  const saic::Rendezvous env(ep);
  saic::Codebook cb;
  cb.bits = m.bits;
  for (auto c : View(m.codes)) cb.code.push_back(c);
  std::printf("%s", saic::CodebookMap(env, cb).c_str());
}

void PrintStats(const msg::ChannelStats& s) {
  std::printf(
      "channel run %llu phase %u tick %llu settings version %u (from tick %llu): budget %u "
      "bits%s, erasure %g, flip %g\n"
      "  messages %llu bits %llu truncated %llu erased %llu flipped_bits %llu\n"
      "  per second: messages %.0f bits %.0f truncated %.0f erased %.0f flipped %.0f\n",
      static_cast<unsigned long long>(s.run_id), s.phase_index,
      static_cast<unsigned long long>(s.tick), s.settings_version,
      static_cast<unsigned long long>(s.settings_tick), s.budget,
      PerSender(View(s.sender_budgets)).c_str(), s.erasure, s.flip,
      static_cast<unsigned long long>(s.messages), static_cast<unsigned long long>(s.bits),
      static_cast<unsigned long long>(s.truncated), static_cast<unsigned long long>(s.erased),
      static_cast<unsigned long long>(s.flipped_bits), s.messages_per_s, s.bits_per_s,
      s.truncated_per_s, s.erased_per_s, s.flipped_bits_per_s);
}

std::vector<std::string> AllAgentPartitions() {
  std::vector<std::string> v;
  for (int i = 1; i <= saic::kMaxAgents; ++i) v.push_back(AgentPartition(i));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  ShutdownSignal::Install();
  CLI::App app{"saic-ctl: inspect a running saic system over DDS"};
  app.require_subcommand(1);
  int domain = 0;
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 230));
  int timeout_s = 5;  // how long `channel set` and `channel show` wait for the channel
  AddTimeoutOption(app, timeout_s);

  auto* status = app.add_subcommand(
      "status", "every process: role, pid, state, width, drops by reason; the phase's progress");
  double status_s = 2.0;
  status->add_option("--seconds", status_s, "how long to listen");

  auto* results = app.add_subcommand("results", "the coordinator's results: J, J* per scheme, B");
  double results_s = 2.0;
  results->add_option("--seconds", results_s, "how long to listen");

  auto* topics = app.add_subcommand("topics", "the topics on the domain, from discovery");
  double topics_s = 2.0;
  topics->add_option("--seconds", topics_s, "how long to listen");

  auto* echo = app.add_subcommand("echo", "print a topic's samples as text");
  std::string topic;
  int agent = 0, count = 10;
  double echo_s = 5.0;
  echo->add_option("topic", topic,
                   "saic_phase_control, saic_process_status, saic_step_result, "
                   "saic_observation, saic_code, saic_delivered, saic_action, "
                   "saic_codebook, saic_qtable, saic_phase_summary, saic_progress, "
                   "saic_result")
      ->required();
  echo->add_option("--agent", agent, "only this agent's partition (per-agent topics)")
      ->check(CLI::Range(1, saic::kMaxAgents));
  echo->add_option("--count", count, "stop after N samples (0: until --seconds)")
      ->check(CLI::Range(0, 1000000));
  echo->add_option("--seconds", echo_s, "stop after S seconds");

  auto* codebook = app.add_subcommand("codebook", "codebooks");
  auto* show = codebook->add_subcommand("show", "the agent's latest codebooks as grid maps");
  int cb_agent = 1;
  double cb_s = 2.0;
  show->add_option("--agent", cb_agent, "agent id")->check(CLI::Range(1, saic::kMaxAgents));
  show->add_option("--seconds", cb_s, "how long to listen");
  codebook->require_subcommand(1);

  auto* channel = app.add_subcommand("channel", "the rate-limited channel");
  channel->require_subcommand(1);
  auto* ch_set = channel->add_subcommand("set", "new settings, applied from the next tick");
  int budget = -1, budget_agent = 0;
  double erasure = 0.0, flip = 0.0, wait_s = 10.0;
  ch_set->add_option("--bits", budget, "C, bits per step per direction")
      ->required()
      ->check(CLI::Range(0, 30));
  ch_set
      ->add_option("--agent", budget_agent,
                   "only sender I's budget (1..K; the others' stay as they are); "
                   "without: every sender's")
      ->check(CLI::Range(1, saic::kMaxAgents));
  ch_set->add_option("--erasure", erasure, "probability a message is lost")
      ->check(CLI::Range(0.0, 1.0));
  ch_set->add_option("--flip", flip, "probability a carried bit is inverted")
      ->check(CLI::Range(0.0, 1.0));
  ch_set->add_option("--wait-s", wait_s, "how long to wait for the channel to apply them");
  auto* ch_show = channel->add_subcommand("show", "the settings in effect and the statistics");
  double show_s = 2.0;
  ch_show->add_option("--seconds", show_s, "how long to listen");

  if (const auto rc = ParseOptions(app, argc, argv)) return *rc;
  const Ms timeout(static_cast<long>(timeout_s) * 1000);
  return RunProcess("saic-ctl", [&]() -> int {
    Participant p(static_cast<dds_domainid_t>(domain));
    if (*status) {
      std::map<std::string, msg::ProcessStatus> latest;
      Topic<msg::ProcessStatus> t = MakeTopic<msg::ProcessStatus>(p);
      Inbox<msg::ProcessStatus> inbox(p, p, t);
      // The environment's progress, read while the status comes in (Monitor: best effort).
      Topic<msg::Progress> pt = MakeTopic<msg::Progress>(p);
      Inbox<msg::Progress> progress(p, p, pt, Qos::Monitor());
      // The channel's statistics (durable: the latest comes at once), for budgets per sender.
      Topic<msg::ChannelStats> ct = MakeTopic<msg::ChannelStats>(p);
      Inbox<msg::ChannelStats> channel_stats(p, p, ct);
      try {
        inbox.Pump(
            [&](const msg::ProcessStatus& s) {
              if (Drops().Keep(ValidateProcessStatus(s, {}), "process status")) latest[s.name] = s;
            },
            [] { return false; }, Ms(static_cast<long>(status_s * 1000)), "status");
      } catch (const Timeout&) {
      }
      std::optional<msg::Progress> last;
      progress.Drain([&](const msg::Progress& s) {
        if (Drops().Keep(ValidateProgress(s, {}), "progress")) last = s;
      });
      // The newest settings' budgets per sender, when they differ (else nothing is printed).
      std::string budgets;
      std::uint64_t budgets_run = 0;
      std::uint32_t budgets_version = 0;
      channel_stats.Drain([&](const msg::ChannelStats& s) {
        if (!Drops().Keep(ValidateChannelStats(s, {}), "channel statistics")) return;
        if (s.run_id < budgets_run ||
            (s.run_id == budgets_run && s.settings_version < budgets_version))
          return;
        budgets_run = s.run_id;
        budgets_version = s.settings_version;
        const std::string u = Uneven(View(s.sender_budgets));
        budgets = u.empty() ? ""
                            : "budgets per sender: " + u + " (budget " + std::to_string(s.budget) +
                                  " bits, settings version " + std::to_string(s.settings_version) +
                                  " from tick " + std::to_string(s.settings_tick) + ")";
      });
      std::printf("%-12s %-12s %5s %8s %8s %5s %-16s %9s %9s %10s %4s  %-24s %s\n", "process",
                  "role", "agent", "pid", "state", "phase", "kind", "episode", "ticks/s",
                  "checkpoint", "bits", "drops", "detail");
      // The run's processes in the table's order (saic/dds/processes.h), then any other.
      std::vector<std::string> order;
      for (const ProcessId& id : RunProcesses(saic::kMaxAgents))
        if (latest.count(id.name)) order.push_back(id.name);
      for (const auto& [name, s] : latest)
        if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
      for (const std::string& name : order) {
        const msg::ProcessStatus& s = latest.at(name);
        // The newest checkpoint held of the phase (a resumable run), by its step.
        const std::string ckpt = s.has_checkpoint ? std::to_string(s.checkpoint_tick) : "-";
        // Width: an agent's codes (0 without communication); "-" for the other roles.
        const std::string bits = s.role == saic_msg_ROLE_AGENT ? std::to_string(s.bits) : "-";
        std::printf("%-12s %-12s %5u %8u %8s %5u %-16s %9llu %9.0f %10s %4s  %-24s %s\n",
                    name.c_str(), RoleName(s.role), s.agent_id, s.pid, StateName(s.state),
                    s.phase_index, KindName(s.kind), static_cast<unsigned long long>(s.episode),
                    s.ticks_per_s, ckpt.c_str(), bits.c_str(), DropsOf(s).c_str(), s.detail);
      }
      if (latest.empty()) std::printf("(no saic process on domain %d)\n", domain);
      // Below the table, after an empty line: the environment's latest progress.
      if (last) {
        std::printf("\n");
        PrintProgress(*last);
      } else if (!latest.empty()) {
        std::printf("\nprogress: none (no phase stepping)\n");
      }
      if (!budgets.empty()) std::printf("%s\n", budgets.c_str());
      return latest.empty() ? kExitPeer : kExitOk;
    }
    if (*results) {
      // Durable (one instance per scheme and width): every result of the run arrives at once.
      std::map<std::tuple<unsigned long long, int, int>, msg::Result> all;
      Topic<msg::Result> t = MakeTopic<msg::Result>(p);
      Inbox<msg::Result> inbox(p, p, t);
      try {
        inbox.Pump(
            [&](const msg::Result& r) {
              if (Drops().Keep(ValidateResult(r, {}), "result"))
                all[{r.run_id, static_cast<int>(r.scheme), r.bits}] = r;
            },
            [] { return false; }, Ms(static_cast<long>(results_s * 1000)), "results");
      } catch (const Timeout&) {
      }
      std::printf("%6s %-18s %4s %14s %14s %9s  %s\n", "run", "scheme", "bits", "J", "J*", "J/J*",
                  "");
      for (const auto& [key, r] : all)
        std::printf("%6llu %-18s %4u %14.9f %14.9f %9.6f  %s\n",
                    static_cast<unsigned long long>(r.run_id),
                    saic::SchemeName(FromWire(r.scheme)).c_str(), r.bits, r.objective, r.optimum,
                    r.normalized, r.is_run_result ? "the run's result" : "");
      if (all.empty()) std::printf("(no results on domain %d)\n", domain);
      return all.empty() ? kExitPeer : kExitOk;
    }
    if (*topics) {
      const auto eps = DiscoverEndpoints(p, Ms(static_cast<long>(topics_s * 1000)));
      std::map<std::string, std::array<int, 2>> counts;
      std::map<std::string, std::string> types;
      std::map<std::string, std::set<std::string>> parts;
      for (const auto& e : eps) {
        if (e.topic.rfind("DCPS", 0) == 0) continue;
        ++counts[e.topic][e.writer ? 0 : 1];
        types[e.topic] = e.type;
        for (const auto& pt : e.partitions) parts[e.topic].insert(pt);
      }
      std::printf("%-24s %-32s %7s %7s  %s\n", "topic", "type", "writers", "readers", "partitions");
      for (const auto& [name, c] : counts) {
        std::string ps;
        for (const auto& pt : parts[name]) ps += (ps.empty() ? "" : ",") + pt;
        std::printf("%-24s %-32s %7d %7d  %s\n", name.c_str(), types[name].c_str(), c[0], c[1],
                    ps.empty() ? "(default)" : ps.c_str());
      }
      return counts.empty() ? kExitPeer : kExitOk;
    }
    if (*echo) {
      const std::vector<std::string> parts =
          agent > 0 ? std::vector<std::string>{AgentPartition(agent)} : AllAgentPartitions();
      if (topic == "saic_phase_control")
        return Echo<msg::PhaseControl>(p, {}, count, echo_s, PrintPhase);
      if (topic == "saic_process_status")
        return Echo<msg::ProcessStatus>(p, {}, count, echo_s, PrintStatus);
      if (topic == "saic_step_result")
        return Echo<msg::StepResultBatch>(p, {}, count, echo_s, PrintResult, true);
      if (topic == "saic_observation")
        return Echo<msg::ObservationBatch>(p, parts, count, echo_s, PrintObservation, true);
      if (topic == "saic_code")
        return Echo<msg::CodeBatch>(p, parts, count, echo_s, PrintCode, true);
      if (topic == "saic_delivered")
        return Echo<msg::DeliveredBatch>(p, parts, count, echo_s, PrintDelivered, true);
      if (topic == "saic_action")
        return Echo<msg::ActionBatch>(p, parts, count, echo_s, PrintAction, true);
      if (topic == "saic_codebook")
        return Echo<msg::Codebook>(p, parts, count, echo_s, PrintCodebook);
      if (topic == "saic_qtable") return Echo<msg::QTable>(p, parts, count, echo_s, PrintQTable);
      if (topic == "saic_phase_summary")
        return Echo<msg::PhaseSummary>(p, {}, count, echo_s, PrintSummary);
      if (topic == "saic_progress")
        return Echo<msg::Progress>(p, {}, count, echo_s, PrintProgress, true,
                                   [](const msg::Progress& s) {
                                     return Drops().Keep(ValidateProgress(s, {}), "progress");
                                   });
      if (topic == "saic_result")
        return Echo<msg::Result>(
            p, {}, count, echo_s, PrintEvaluated, false,
            [](const msg::Result& r) { return Drops().Keep(ValidateResult(r, {}), "result"); });
      spdlog::error("echo: unknown topic '{}'", topic);
      return kExitBadInput;
    }
    if (*show) {
      const CodebookContext ctx = AnyCodebookOf(cb_agent);
      return Echo<msg::Codebook>(p, {AgentPartition(cb_agent)}, 0, cb_s, PrintCodebook, false,
                                 [&](const msg::Codebook& m) {
                                   return Drops().Keep(ValidateCodebook(m, ctx), "codebook");
                                 });
    }
    // The channel's latest statistics: of every run's instance, the newest (the durable history
    // arrives first, then about one sample a second), over a window of `seconds` once the
    // first came; the wait for the first lasts --timeout-s (the channel is a peer).
    Topic<msg::ChannelStats> stats_topic = MakeTopic<msg::ChannelStats>(p);
    // (a sample's sequences are views into DDS's buffer: the budgets per sender are copied)
    std::vector<std::uint16_t> latest_senders;
    auto keep = [&](msg::ChannelStats* out, const msg::ChannelStats& st) {
      *out = st;
      const auto v = View(st.sender_budgets);
      latest_senders.assign(v.begin(), v.end());
      Borrow(out->sender_budgets, latest_senders);
    };
    auto latest_stats = [&](Inbox<msg::ChannelStats>& stats, double seconds,
                            msg::ChannelStats* out) {
      const Ms window(static_cast<long>(seconds * 1000));
      const auto start = std::chrono::steady_clock::now();
      bool have = false;
      auto newer = [&](const msg::ChannelStats& st) {
        if (!Drops().Keep(ValidateChannelStats(st, {}), "channel statistics")) return;
        if (!have || st.run_id > out->run_id ||
            (st.run_id == out->run_id &&
             (st.settings_version > out->settings_version ||
              (st.settings_version == out->settings_version && st.tick >= out->tick))))
          keep(out, st);
        have = true;
      };
      try {
        stats.Pump(
            newer, [&] { return have && std::chrono::steady_clock::now() - start >= window; },
            std::max(window, timeout), "stats", [] {});
      } catch (const Timeout&) {
      }
      return have;
    };
    if (*ch_show) {
      Inbox<msg::ChannelStats> stats(p, p, stats_topic);
      msg::ChannelStats st{};
      if (!latest_stats(stats, show_s, &st)) {
        spdlog::error("saic-ctl: no channel statistics on domain {} within {} s", domain,
                      timeout_s);
        return kExitPeer;
      }
      PrintStats(st);
      return kExitOk;
    }
    if (*ch_set) {
      // The next version: one more than what the channel reports it applies.
      Inbox<msg::ChannelStats> stats(p, p, stats_topic);
      msg::ChannelStats latest{};
      if (!latest_stats(stats, 1.5, &latest)) {
        spdlog::error("saic-ctl: no channel on domain {} (no statistics within {} s)", domain,
                      timeout_s);
        return kExitPeer;
      }
      Topic<msg::ChannelSettings> settings_topic = MakeTopic<msg::ChannelSettings>(p);
      Writer<msg::ChannelSettings> writer(p, settings_topic);
      AwaitReaders(writer, 1, timeout, "channel reading settings");
      msg::ChannelSettings set{};
      set.run_id = latest.run_id;
      set.version = latest.settings_version + 1;
      set.budget = static_cast<std::uint16_t>(budget);
      // --agent I: sender I's budget, the others' as the channel applies them now (one per
      // agent of the run in its statistics); the settings name every sender's.
      std::vector<std::uint16_t> senders;
      if (budget_agent > 0) {
        const auto now = View(latest.sender_budgets);
        if (now.empty()) {
          spdlog::error("saic-ctl: --agent {}: the channel reports no budgets per sender",
                        budget_agent);
          return kExitFailed;
        }
        if (budget_agent > static_cast<int>(now.size())) {
          spdlog::error("saic-ctl: --agent {}: the run has {} agents (1..{})", budget_agent,
                        now.size(), now.size());
          return kExitBadInput;
        }
        senders.assign(now.begin(), now.end());
        senders[static_cast<std::size_t>(budget_agent - 1)] = static_cast<std::uint16_t>(budget);
        set.budget = *std::min_element(senders.begin(), senders.end());
        if (std::all_of(senders.begin(), senders.end(), [&](auto c) { return c == senders[0]; }))
          senders.clear();  // one budget for all again
        Borrow(set.sender_budgets, senders);
      }
      set.erasure = erasure;
      set.flip = flip;
      set.request_id = NewRequestId();
      writer.Write(set);
      writer.WaitForAcks(std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count());
      // Wait until the channel says it applies them: this very request, by its id. Another
      // setter's request that took the version (or a later one) means this one was dropped.
      bool applied = false, taken = false;
      try {
        stats.Pump(
            [&](const msg::ChannelStats& st) {
              if (!Drops().Keep(ValidateChannelStats(st, {}), "channel statistics")) return;
              if (st.settings_request_id == set.request_id)
                keep(&latest, st), applied = true;
              else if (st.settings_version >= set.version)
                keep(&latest, st), taken = true;
            },
            [&] { return applied || taken; }, Ms(static_cast<long>(wait_s * 1000)),
            "applied settings");
      } catch (const Timeout&) {
        spdlog::error(
            "saic-ctl: the channel did not apply version {} within {} s (is a phase running?)",
            set.version, wait_s);
        return kExitPeer;
      }
      if (!applied) {
        spdlog::error(
            "saic-ctl: version {} went to another setter's request ({:x}, budget {} bits); this "
            "one ({:x}) was dropped",
            latest.settings_version, latest.settings_request_id, latest.budget, set.request_id);
        return kExitFailed;
      }
      std::printf(
          "channel settings version %u applied from tick %llu: budget %u bits%s, erasure %g, "
          "flip %g\n",
          latest.settings_version, static_cast<unsigned long long>(latest.settings_tick),
          latest.budget, PerSender(View(latest.sender_budgets)).c_str(), latest.erasure,
          latest.flip);
      return kExitOk;
    }
    return kExitOk;
  });
}
