// libFuzzer target for the wire-sample validators (saic/dds/validate.h), one topic type per
// executable: SAIC_WIRE_TOPIC names the function below (fuzz/CMakeLists.txt). The input is a
// context and a sample built field by field (wire_codec.h), so every field takes every value.
//
// Besides "never crash, never undefined behaviour", each target checks the validator's
// promises independently: a rejected sample has a reason and a text; an accepted one really has
// the run, phase, agent and tick of its context, at most the entries its phase allows, every
// lane, cell, code, action and episode in range, finite rewards and probabilities, terminated
// strings and known enums. A broken promise aborts with what broke.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>

#include "saic/dds/sequence.h"
#include "wire_codec.h"

namespace saic::fuzz {
namespace {

using dds::Reason;
using dds::StepContext;
using dds::Verdict;

[[noreturn]] void Broken(const char* what, const Verdict& v) {
  std::fprintf(stderr, "validator broke its promise: %s (verdict %s: %s)\n", what,
               std::string(dds::ReasonName(v.reason)).c_str(), v.text.c_str());
  std::abort();
}
#define PROMISE(cond)              \
  do {                             \
    if (!(cond)) Broken(#cond, v); \
  } while (0)

// Every verdict, accepted or not, goes through a drop counter, as in a process. With
// SAIC_FUZZ_VERBOSE set, each verdict is printed (to see what a seed or a crash input does).
void Account(const Verdict& v, std::uint64_t when) {
  static dds::DropCounter drops(std::chrono::seconds(10));
  static const bool verbose = std::getenv("SAIC_FUZZ_VERBOSE") != nullptr;
  if (verbose)
    std::fprintf(stderr, "verdict: %s%s%s\n", std::string(dds::ReasonName(v.reason)).c_str(),
                 v.ok() ? "" : ": ", v.text.c_str());
  if (v.ok()) return;
  PROMISE(!v.text.empty());
  PROMISE(dds::ReasonName(v.reason) != "unknown");
  const dds::DropCounter::Clock::time_point t{std::chrono::milliseconds(when % (1u << 30))};
  if (drops.Count(v.reason, t)) PROMISE(!drops.Describe(v.reason).empty());
  PROMISE(drops.count(v.reason) >= 1 && drops.since_last_line(v.reason) >= 1);
  PROMISE(drops.Summary() != "none");
}

template <class E>
long long Raw(const E& e) {
  std::int32_t v = 0;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

template <std::size_t N>
bool Terminated(const char (&s)[N]) {
  return std::memchr(s, '\0', N) != nullptr;
}

bool InUnit(double p) { return p >= 0.0 && p <= 1.0; }
bool Rate(double r) { return std::isfinite(r) && r >= 0.0; }

void CheckHeader(const Verdict& v, std::uint64_t run_id, std::uint32_t phase, std::uint64_t tick,
                 const StepContext& ctx) {
  PROMISE(run_id == ctx.run_id);
  PROMISE(phase == ctx.phase_index);
  PROMISE(tick >= ctx.ticks.first && tick <= ctx.ticks.last);
}

void CheckAgent(const Verdict& v, unsigned id, const StepContext& ctx) {
  PROMISE(id >= 1 && static_cast<int>(id) <= ctx.agents);
  PROMISE(ctx.agent_id == 0 || static_cast<int>(id) == ctx.agent_id);
}

// Entries of an accepted batch: the count its phase allows, lanes in range and in order (a lane
// twice only where `per_lane` is 2), episodes below K where `has_episode` says so.
template <class Lane, class HasEpisode>
void CheckEntries(const Verdict& v, std::span<const Lane> lanes, const StepContext& ctx,
                  int per_lane, int bound, HasEpisode has_episode) {
  PROMISE(lanes.size() <= static_cast<std::size_t>(per_lane) * static_cast<std::size_t>(ctx.lanes));
  PROMISE(lanes.size() <= static_cast<std::size_t>(bound));
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    PROMISE(static_cast<int>(lanes[k].lane) < ctx.lanes);
    if (k > 0) {
      PROMISE(lanes[k].lane >= lanes[k - 1].lane);
      if (per_lane == 1) PROMISE(lanes[k].lane != lanes[k - 1].lane);
      if (k > 1) PROMISE(lanes[k].lane != lanes[k - 2].lane);  // at most twice
    }
    if (ctx.episodes > 0 && has_episode(lanes[k]))
      PROMISE(static_cast<std::int64_t>(lanes[k].episode) < ctx.episodes);
  }
}

constexpr auto kAlways = [](const auto&) { return true; };

template <class Sample>
Header HeaderOf(const Sample& s) {
  Header h;
  h.run_id = s.run_id;
  h.phase_index = s.phase_index;
  h.tick = s.tick;
  if constexpr (requires { s.agent_id; }) h.agent_id = s.agent_id;
  return h;
}

// --- per-step traffic
// -----------------------------------------------------------------------------

void CheckObservationEntries(const Verdict& v, std::span<const msg::ObservationLane> lanes,
                             const StepContext& ctx) {
  CheckEntries(v, lanes, ctx, 2, msg::kMaxLaneEntries,
               [](const msg::ObservationLane& o) { return !o.idle; });
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::ObservationLane& o = lanes[k];
    if (o.final_observation)
      PROMISE(k + 1 < lanes.size() && lanes[k + 1].lane == o.lane && lanes[k + 1].truncated);
    if (o.truncated) PROMISE(k > 0 && lanes[k - 1].final_observation);
    PROMISE(std::isfinite(o.reward));
    PROMISE(!(o.idle && o.final_observation));
    PROMISE(o.pending || !(o.terminated || o.truncated || o.stuck));
    if (!o.idle) PROMISE(o.cell >= 1 && static_cast<int>(o.cell) <= ctx.cells);
  }
}

[[maybe_unused]] void FuzzObservations(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::ObservationBatch, msg::ObservationLane> s, partner;
  Fields(in, s);
  Fields(in, partner);
  const StepContext ctx = MakeStepContext(cb, HeaderOf(s.sample));
  {
    const Verdict v = dds::ValidateObservations(s.sample, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) {
      CheckHeader(v, s.sample.run_id, s.sample.phase_index, s.sample.tick, ctx);
      CheckAgent(v, s.sample.agent_id, ctx);
      CheckObservationEntries(v, dds::View(s.sample.lanes), ctx);
    }
  }
  {
    const Verdict v = dds::ValidateObservationLanes(partner.elements, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) CheckObservationEntries(v, partner.elements, ctx);
  }
  {
    const Verdict v = dds::ValidateJointObservations(s.elements, partner.elements);
    Account(v, cb.first_tick);
    if (v.ok()) {
      PROMISE(s.elements.size() == partner.elements.size());
      for (std::size_t k = 0; k < s.elements.size(); ++k)
        PROMISE(s.elements[k].lane == partner.elements[k].lane &&
                s.elements[k].episode == partner.elements[k].episode &&
                s.elements[k].idle == partner.elements[k].idle);
    }
  }
}

void CheckCodes(const Verdict& v, std::span<const msg::CodeLane> lanes, const StepContext& ctx) {
  CheckEntries(v, lanes, ctx, 2, msg::kMaxLaneEntries, kAlways);
  for (const msg::CodeLane& c : lanes) {
    PROMISE(static_cast<int>(c.bits) <= ctx.max_bits);
    PROMISE(c.code < (1u << c.bits));
  }
}

[[maybe_unused]] void FuzzCodes(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::CodeBatch, msg::CodeLane> s, more;
  Fields(in, s);
  Fields(in, more);
  const StepContext ctx = MakeStepContext(cb, HeaderOf(s.sample));
  {
    const Verdict v = dds::ValidateCodes(s.sample, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) {
      CheckHeader(v, s.sample.run_id, s.sample.phase_index, s.sample.tick, ctx);
      CheckAgent(v, s.sample.agent_id, ctx);
      CheckCodes(v, dds::View(s.sample.lanes), ctx);
    }
  }
  const Verdict v = dds::ValidateCodeLanes(more.elements, ctx);
  Account(v, cb.first_tick);
  if (v.ok()) CheckCodes(v, more.elements, ctx);
}

// An accepted sample's budgets per sender: none, or one per agent of the team (any of 2..4
// when the context names none), each in range, `budget` (>= 0) their smallest.
template <class Seq>
void CheckSenderBudgets(const Verdict& v, const Seq& seq, int budget, int agents, int max_budget) {
  const auto budgets = dds::View(seq);
  PROMISE(budgets.size() == seq._length);
  if (budgets.empty()) return;
  PROMISE(agents == 0 ? budgets.size() >= 2 && budgets.size() <= msg::kMaxAgents
                      : budgets.size() == static_cast<std::size_t>(agents));
  for (auto c : budgets) PROMISE(static_cast<int>(c) <= max_budget);
  if (budget >= 0)
    PROMISE(static_cast<int>(*std::min_element(budgets.begin(), budgets.end())) == budget);
}

void CheckDelivered(const Verdict& v, std::span<const msg::DeliveredLane> lanes, int budget,
                    const StepContext& ctx) {
  CheckEntries(v, lanes, ctx, 2, msg::kMaxLaneEntries, kAlways);
  for (const msg::DeliveredLane& d : lanes) {
    PROMISE(static_cast<int>(d.bits) <= std::min(budget, ctx.max_bits));
    PROMISE(d.code < (1u << d.bits));
    PROMISE(d.flipped <= d.bits);
    PROMISE(!d.erased || (d.code == 0 && d.flipped == 0));
  }
}

[[maybe_unused]] void FuzzDelivered(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::DeliveredBatch, msg::DeliveredLane> s;
  Owned<msg::ObservationBatch, msg::ObservationLane> own;
  Fields(in, s);
  Fields(in, own);
  const StepContext ctx = MakeStepContext(cb, HeaderOf(s.sample));
  {
    const Verdict v = dds::ValidateDelivered(s.sample, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) {
      CheckHeader(v, s.sample.run_id, s.sample.phase_index, s.sample.tick, ctx);
      CheckAgent(v, s.sample.agent_id, ctx);
      PROMISE(s.sample.sender_id >= 1 && static_cast<int>(s.sample.sender_id) <= ctx.agents);
      PROMISE(s.sample.sender_id != s.sample.agent_id);
      PROMISE(static_cast<int>(s.sample.budget) <= ctx.max_budget);
      CheckSenderBudgets(v, s.sample.sender_budgets, -1, ctx.agents, ctx.max_budget);
      const auto senders = dds::View(s.sample.sender_budgets);
      PROMISE(senders.empty() || senders[s.sample.sender_id - 1] == s.sample.budget);
      CheckDelivered(v, dds::View(s.sample.lanes), s.sample.budget, ctx);
    }
  }
  {
    const int budget = cb.max_budget % 31;
    const Verdict v = dds::ValidateDeliveredLanes(s.elements, budget, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) CheckDelivered(v, s.elements, budget, ctx);
  }
  const Verdict v = dds::ValidateDeliveredMatch(own.elements, s.elements);
  Account(v, cb.first_tick);
  if (v.ok()) {
    std::size_t k = 0;
    for (const msg::ObservationLane& o : own.elements) {
      if (o.idle) continue;
      PROMISE(k < s.elements.size());
      PROMISE(s.elements[k].lane == o.lane && s.elements[k].episode == o.episode &&
              s.elements[k].step == o.step);
      ++k;
    }
    PROMISE(k == s.elements.size());
  }
}

void CheckActions(const Verdict& v, std::span<const msg::ActionLane> lanes,
                  const StepContext& ctx) {
  CheckEntries(v, lanes, ctx, 1, msg::kMaxLanes, kAlways);
  for (const msg::ActionLane& a : lanes) PROMISE(static_cast<int>(a.action) < ctx.actions);
}

[[maybe_unused]] void FuzzActions(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::ActionBatch, msg::ActionLane> s;
  Owned<msg::ObservationBatch, msg::ObservationLane> obs;
  Fields(in, s);
  Fields(in, obs);
  const StepContext ctx = MakeStepContext(cb, HeaderOf(s.sample));
  {
    const Verdict v = dds::ValidateActions(s.sample, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) {
      CheckHeader(v, s.sample.run_id, s.sample.phase_index, s.sample.tick, ctx);
      CheckAgent(v, s.sample.agent_id, ctx);
      CheckActions(v, dds::View(s.sample.lanes), ctx);
    }
  }
  {
    const Verdict v = dds::ValidateActionLanes(s.elements, ctx);
    Account(v, cb.first_tick);
    if (v.ok()) CheckActions(v, s.elements, ctx);
  }
  const Verdict v = dds::ValidateActionsMatch(obs.elements, s.elements);
  Account(v, cb.first_tick);
  if (v.ok()) {
    std::size_t k = 0;
    for (const msg::ObservationLane& o : obs.elements) {
      if (o.idle || o.final_observation) continue;
      PROMISE(k < s.elements.size());
      PROMISE(s.elements[k].lane == o.lane && s.elements[k].episode == o.episode);
      ++k;
    }
    PROMISE(k == s.elements.size());
  }
}

[[maybe_unused]] void FuzzStepResults(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::StepResultBatch, msg::StepResultLane> s;
  Fields(in, s);
  const StepContext ctx = MakeStepContext(cb, HeaderOf(s.sample));
  const Verdict v = dds::ValidateStepResults(s.sample, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  CheckHeader(v, s.sample.run_id, s.sample.phase_index, s.sample.tick, ctx);
  if (ctx.episodes > 0)
    PROMISE(s.sample.episodes_finished <= static_cast<std::uint64_t>(ctx.episodes));
  const auto lanes = dds::View(s.sample.lanes);
  CheckEntries(v, lanes, ctx, 1, msg::kMaxLanes, kAlways);
  for (const msg::StepResultLane& r : lanes) {
    PROMISE(std::isfinite(r.reward) && std::isfinite(r.episode_return));
    PROMISE(r.done == (r.terminated || r.truncated || r.stuck));
  }
}

// --- control and monitoring --------------------------------------------------------------------

[[maybe_unused]] void FuzzPhaseControl(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::PhaseControl, std::uint8_t> o;
  Fields(in, o);
  const msg::PhaseControl& c = o.sample;
  dds::PhaseControlContext ctx;
  ctx.run_id = cb.match & kMatchRun ? c.run_id : cb.run_id;
  ctx.have_phase = (cb.flags & 1u) != 0;
  ctx.last_phase = cb.match & kMatchPhase ? c.phase_index - 1u : cb.phase_index;
  ctx.max_bits = cb.max_bits % 17;
  ctx.max_lanes = 1 + cb.lanes % msg::kMaxLanes;
  ctx.agents = TeamOf(cb);
  const Verdict v = dds::ValidatePhaseControl(c, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(c.run_id != 0 && (ctx.run_id == 0 || c.run_id == ctx.run_id));
  PROMISE(!ctx.have_phase || c.phase_index > ctx.last_phase);
  PROMISE(Raw(c.kind) >= saic_msg_PHASE_NONE && Raw(c.kind) <= saic_msg_PHASE_DONE);
  PROMISE(dds::KnownScheme(Raw(c.scheme)));
  PROMISE(Terminated(c.config));
  if (Raw(c.kind) != saic_msg_PHASE_DONE) {
    PROMISE(c.episodes >= 1 && c.lanes >= 1 && static_cast<int>(c.lanes) <= ctx.max_lanes);
    PROMISE(static_cast<int>(c.bits) <= ctx.max_bits);
    // widths: none, or one per agent of the team (any of 2..4) with bits their largest
    const std::uint32_t n = c.widths._length;
    PROMISE(n == 0 || (n >= 2 && n <= msg::kMaxAgents &&
                       (ctx.agents == 0 || n == static_cast<std::uint32_t>(ctx.agents))));
    if (n > 0) {
      const auto w = dds::View(c.widths);
      PROMISE(*std::max_element(w.begin(), w.end()) == c.bits);
    }
  }
}

[[maybe_unused]] void FuzzCodebook(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::Codebook, std::uint16_t> s;
  Fields(in, s);
  const msg::Codebook& m = s.sample;
  dds::CodebookContext ctx;
  ctx.run_id = cb.match & kMatchRun ? m.run_id : cb.run_id;
  ctx.agent_id = cb.match & kMatchAgent && (m.agent_id == 1 || m.agent_id == 2)
                     ? m.agent_id
                     : 1 + cb.agent_id % 2;
  const long long scheme = Raw(m.scheme);
  const int known = cb.match & kMatchScheme && scheme >= 0 && scheme <= 5 ? static_cast<int>(scheme)
                                                                          : cb.scheme % 6;
  // flags bit 2: any scheme, bit 3: any B (an agent's rate set), bit 4: any grid (saic-ctl).
  if (!(cb.flags & 4u)) ctx.scheme = static_cast<msg::Scheme>(known);
  if (!(cb.flags & 8u)) ctx.bits = cb.match & kMatchBits ? m.bits : cb.bits % 17;
  // The version held: of every instance, or (bit 5) of one instance only, the context's scheme
  // and B; the validator must ask with the sample's scheme and B, both valid by then.
  int asked = 0;
  long long asked_scheme = -1;
  int asked_bits = -1;
  std::uint32_t held = 0;
  ctx.held_version = [&](msg::Scheme s, int bits) {
    ++asked;
    asked_scheme = Raw(s);
    asked_bits = bits;
    held = !(cb.flags & 32u) || (Raw(s) == cb.scheme % 6 && bits == cb.bits % 17) ? cb.version : 0;
    return held;
  };
  const bool grid_ok = m.grid >= 2 && m.grid <= 64;
  if (!(cb.flags & 16u)) {
    ctx.grid = cb.match & kMatchGrid && grid_ok ? m.grid : GridOf(cb);
    ctx.goal = cb.match & kMatchGrid && grid_ok ? m.goal : 1 + cb.goal % (ctx.grid * ctx.grid);
  }
  ctx.max_bits = cb.max_bits % 17;
  const Verdict v = dds::ValidateCodebook(m, ctx);
  Account(v, cb.first_tick);
  PROMISE(asked <= 1);
  if (asked == 1)  // the sample's own scheme and B, both valid
    PROMISE(asked_scheme == scheme && asked_scheme >= 0 && asked_scheme <= 5 &&
            asked_bits == static_cast<int>(m.bits) && asked_bits <= ctx.max_bits);
  if (!v.ok()) return;
  PROMISE(m.run_id != 0 && (ctx.run_id == 0 || m.run_id == ctx.run_id));
  PROMISE(static_cast<int>(m.agent_id) == ctx.agent_id);
  PROMISE(scheme >= 0 && scheme <= 5 && (!ctx.scheme || scheme == known));
  PROMISE(!ctx.bits || static_cast<int>(m.bits) == *ctx.bits);
  PROMISE(static_cast<int>(m.bits) <= ctx.max_bits && asked == 1 && m.version > held);
  if (ctx.grid != 0)
    PROMISE(m.grid == ctx.grid && m.goal == ctx.goal);
  else
    PROMISE(grid_ok && m.goal >= 1 && m.goal <= m.grid * m.grid);
  PROMISE(m.codes._length == static_cast<std::uint32_t>(m.grid * m.grid));
  for (std::uint16_t code : dds::View(m.codes)) PROMISE(code < (1u << m.bits));
}

[[maybe_unused]] void FuzzChannelSettings(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::ChannelSettings, std::uint16_t> o;
  Fields(in, o);
  const msg::ChannelSettings& s = o.sample;
  dds::ChannelSettingsContext ctx;
  ctx.run_id = cb.match & kMatchRun ? s.run_id : cb.run_id;
  ctx.version = cb.version;
  ctx.max_budget = cb.max_budget % 31;
  ctx.agents = TeamOf(cb);
  const Verdict v = dds::ValidateChannelSettings(s, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(s.run_id == 0 || ctx.run_id == 0 || s.run_id == ctx.run_id);
  PROMISE(s.version > ctx.version && static_cast<int>(s.budget) <= ctx.max_budget);
  PROMISE(InUnit(s.erasure) && InUnit(s.flip));
  CheckSenderBudgets(v, s.sender_budgets, s.budget, ctx.agents, ctx.max_budget);
}

[[maybe_unused]] void FuzzChannelStats(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::ChannelStats, std::uint16_t> o;
  Fields(in, o);
  const msg::ChannelStats& s = o.sample;
  dds::ChannelStatsContext ctx;
  ctx.run_id = cb.match & kMatchRun ? s.run_id : cb.run_id;
  ctx.max_budget = cb.max_budget % 31;
  ctx.agents = TeamOf(cb);
  const Verdict v = dds::ValidateChannelStats(s, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(ctx.run_id == 0 || s.run_id == ctx.run_id);
  PROMISE(static_cast<int>(s.budget) <= ctx.max_budget && InUnit(s.erasure) && InUnit(s.flip));
  PROMISE(s.truncated <= s.messages && s.erased <= s.messages && s.flipped_bits <= s.bits);
  PROMISE(s.settings_version > 0 || s.settings_request_id == 0);
  PROMISE(Rate(s.messages_per_s) && Rate(s.bits_per_s) && Rate(s.truncated_per_s) &&
          Rate(s.erased_per_s) && Rate(s.flipped_bits_per_s));
  CheckSenderBudgets(v, s.sender_budgets, s.budget, ctx.agents, ctx.max_budget);
}

[[maybe_unused]] void FuzzProcessStatus(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  msg::ProcessStatus s{};
  Fields(in, s);
  dds::ProcessStatusContext ctx;
  const Verdict v = dds::ValidateProcessStatus(s, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(Terminated(s.name) && s.name[0] != '\0' && Terminated(s.detail));
  PROMISE(Raw(s.role) >= saic_msg_ROLE_ENVIRONMENT && Raw(s.role) <= saic_msg_ROLE_CTL);
  PROMISE(Raw(s.state) >= saic_msg_STATE_STARTING && Raw(s.state) <= saic_msg_STATE_FAILED);
  PROMISE(Raw(s.kind) >= saic_msg_PHASE_NONE && Raw(s.kind) <= saic_msg_PHASE_DONE);
  if (Raw(s.role) == saic_msg_ROLE_AGENT)
    PROMISE(s.agent_id >= 1 && static_cast<int>(s.agent_id) <= ctx.agents);
  else
    PROMISE(s.agent_id == 0);
  PROMISE(Rate(s.ticks_per_s));
  PROMISE(Raw(s.role) == saic_msg_ROLE_AGENT ? static_cast<int>(s.bits) <= ctx.max_bits
                                             : s.bits == 0);
  PROMISE(s.drops[0] == 0);
}

[[maybe_unused]] void FuzzProgress(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  msg::Progress p{};
  Fields(in, p);
  dds::ProgressContext ctx;
  ctx.run_id = cb.match & kMatchRun ? p.run_id : cb.run_id;
  ctx.max_bits = cb.max_bits % 17;
  const Verdict v = dds::ValidateProgress(p, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(p.run_id != 0 && (ctx.run_id == 0 || p.run_id == ctx.run_id));
  PROMISE(Raw(p.kind) >= saic_msg_PHASE_CENTRALIZED &&
          Raw(p.kind) <= saic_msg_PHASE_GREEDY_EXECUTION);
  PROMISE(dds::KnownScheme(Raw(p.scheme)) && static_cast<int>(p.bits) <= ctx.max_bits);
  PROMISE(p.episodes >= 1 && p.episodes_done <= p.episodes);
  PROMISE(p.window_episodes <= p.episodes_done);
  PROMISE(Rate(p.window_s) && Rate(p.lane_steps_per_s) && std::isfinite(p.window_mean_return));
  PROMISE(p.window_episodes > 0 || p.window_mean_return == 0.0);
}

[[maybe_unused]] void FuzzResult(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  msg::Result r{};
  Fields(in, r);
  dds::ResultContext ctx;
  ctx.run_id = cb.match & kMatchRun ? r.run_id : cb.run_id;
  ctx.max_bits = cb.max_bits % 17;
  const Verdict v = dds::ValidateResult(r, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(r.run_id != 0 && (ctx.run_id == 0 || r.run_id == ctx.run_id));
  PROMISE(dds::KnownScheme(Raw(r.scheme)) && static_cast<int>(r.bits) <= ctx.max_bits);
  PROMISE(std::isfinite(r.objective) && std::isfinite(r.optimum) && r.optimum > 0.0);
  PROMISE(std::isfinite(r.normalized));
  PROMISE(std::abs(r.normalized - r.objective / r.optimum) <=
          1e-9 * std::max(1.0, std::abs(r.objective / r.optimum)));
}

// --- end-of-phase reports -----------------------------------------------------------------------

[[maybe_unused]] void FuzzPhaseSummary(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  Owned<msg::PhaseSummary, double> s;
  Fields(in, s);
  const msg::PhaseSummary& m = s.sample;
  dds::PhaseSummaryContext ctx;
  ctx.run_id = cb.match & kMatchRun ? m.run_id : cb.run_id;
  ctx.phase_index = cb.match & kMatchPhase ? m.phase_index : cb.phase_index;
  ctx.cells = cb.match & kMatchGrid && m.cells >= 4 && m.cells <= msg::kMaxCells
                  ? m.cells
                  : GridOf(cb) * GridOf(cb);
  ctx.episodes = cb.episodes;
  const Verdict v = dds::ValidatePhaseSummary(m, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(m.run_id == ctx.run_id && m.phase_index == ctx.phase_index);
  PROMISE(static_cast<int>(m.agents) == ctx.agents && static_cast<int>(m.cells) == ctx.cells);
  PROMISE(ctx.episodes == 0 || m.episodes == static_cast<std::uint64_t>(ctx.episodes));
  PROMISE(m.stuck_episodes + m.truncated_episodes >= m.stuck_episodes);  // no wrap-around
  PROMISE(m.stuck_episodes + m.truncated_episodes <= m.episodes);
  PROMISE(m.visit_tail_fraction > 0.0 && m.visit_tail_fraction <= 1.0);
  PROMISE(m.visits._length == static_cast<std::uint32_t>(ctx.agents * ctx.cells));
  for (double x : dds::View(m.visits)) PROMISE(Rate(x));
}

[[maybe_unused]] void FuzzQTable(ByteReader& in) {
  ContextBytes cb;
  Fields(in, cb);
  OwnedQTable s;
  Fields(in, s);
  const msg::QTable& t = s.sample;
  dds::QTableContext ctx;
  ctx.run_id = cb.match & kMatchRun ? t.run_id : cb.run_id;
  ctx.phase_index = cb.match & kMatchPhase ? t.phase_index : cb.phase_index;
  ctx.agent_id = cb.match & kMatchAgent && (t.agent_id == 1 || t.agent_id == 2)
                     ? t.agent_id
                     : 1 + cb.agent_id % 2;
  const long long scheme = Raw(t.scheme);
  const int known = cb.match & kMatchScheme && scheme >= 0 && scheme <= 5 ? static_cast<int>(scheme)
                                                                          : cb.scheme % 6;
  ctx.scheme = static_cast<msg::Scheme>(known);
  ctx.bits = cb.match & kMatchBits ? t.bits : cb.bits % 17;
  ctx.cells = GridOf(cb) * GridOf(cb);
  // 1 to 6 received codes (0: any): at most 4096 * 6 * 5 values, within kUnboundedElements.
  // With kMatchGrid, the sample's own count when it is one of them.
  const int raw = cb.match & kMatchGrid ? t.received_codes : 1 + cb.goal % 6;
  ctx.received_codes = raw >= 1 && raw <= 6 ? raw : 1;
  if (cb.flags & 2u) ctx.received_codes = 0;
  if (ctx.received_codes == 0 && t.received_codes > 6) return;  // could expect > the input holds
  static_assert(std::uint64_t{msg::kMaxCells} * 6 * 5 <= kUnboundedElements);
  const Verdict v = dds::ValidateQTable(t, ctx);
  Account(v, cb.first_tick);
  if (!v.ok()) return;
  PROMISE(t.run_id == ctx.run_id && t.phase_index == ctx.phase_index);
  PROMISE(static_cast<int>(t.agent_id) == ctx.agent_id && scheme == known);
  PROMISE(static_cast<int>(t.bits) == ctx.bits && static_cast<int>(t.num_actions) == ctx.actions);
  PROMISE(t.received_codes >= 1);
  const std::uint64_t n = static_cast<std::uint64_t>(ctx.cells) * t.received_codes * t.num_actions;
  PROMISE(t.num_states == static_cast<std::uint64_t>(ctx.cells) * t.received_codes);
  PROMISE(t.q._length == n && t.visits._length == n);
  for (double x : dds::View(t.q)) PROMISE(std::isfinite(x));
  for (double x : dds::View(t.visits)) PROMISE(Rate(x));
}

}  // namespace
}  // namespace saic::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  saic::fuzz::ByteReader in(data, size);
  saic::fuzz::SAIC_WIRE_TOPIC(in);
  return 0;
}
