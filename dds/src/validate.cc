#include "saic/dds/validate.h"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <cstring>
#include <type_traits>

namespace saic::dds {
namespace {

// --- building the texts (only when a sample is rejected) ---------------------------------------

void Append(std::string& s, std::string_view v) { s.append(v); }
void Append(std::string& s, const char* v) { s.append(v); }
template <std::integral I>
void Append(std::string& s, I v) {
  if constexpr (std::is_signed_v<I>)
    s.append(std::to_string(static_cast<long long>(v)));
  else
    s.append(std::to_string(static_cast<unsigned long long>(v)));
}
void Append(std::string& s, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  s.append(buf);
}

template <class... T>
Verdict Fail(Reason r, const T&... parts) {
  Verdict v;
  v.reason = r;
  (Append(v.text, parts), ...);
  return v;
}

// "entry 3 (lane 5): "
std::string Where(std::size_t k, unsigned lane) {
  std::string s;
  Append(s, "entry ");
  Append(s, k);
  Append(s, " (lane ");
  Append(s, lane);
  Append(s, "): ");
  return s;
}

// The value of an enum field as the wire's 32-bit signed integer (an IDL enum in CDR): the
// wire may hold any value, and loading one outside the enumeration as the enum type is
// undefined behaviour. Not the C++ underlying type: GCC makes that unsigned for these enums,
// and -1 would be reported as 4294967295.
template <class E>
long long EnumValue(const E& e) {
  static_assert(std::is_enum_v<E> && sizeof(E) == sizeof(std::int32_t));
  std::int32_t v;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

bool InUnit(double p) { return p >= 0.0 && p <= 1.0; }  // false for NaN
bool NonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

// A bounded char array holds a NUL-terminated string.
template <std::size_t N>
bool Terminated(const char (&s)[N]) {
  return std::memchr(s, '\0', N) != nullptr;
}

// --- the parts every batch shares --------------------------------------------------------------

Verdict CheckRun(std::uint64_t run_id, const StepContext& ctx) {
  if (run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", run_id, ", expected ", ctx.run_id);
  return {};
}

Verdict CheckPhase(std::uint32_t phase_index, const StepContext& ctx) {
  if (phase_index != ctx.phase_index)
    return Fail(Reason::kWrongPhase, "phase ", phase_index, ", expected ", ctx.phase_index);
  return {};
}

Verdict CheckTick(std::uint64_t tick, const StepContext& ctx) {
  if (tick < ctx.ticks.first)
    return Fail(Reason::kStale, "tick ", tick, " is before ", ctx.ticks.first);
  if (tick > ctx.ticks.last)
    return Fail(Reason::kFuture, "tick ", tick, " is after ", ctx.ticks.last);
  return {};
}

Verdict CheckAgent(const char* field, unsigned id, const StepContext& ctx) {
  if (ctx.agent_id != 0 && static_cast<int>(id) != ctx.agent_id)
    return Fail(Reason::kWrongAgent, field, " ", id, ", expected ", ctx.agent_id);
  if (id < 1 || static_cast<int>(id) > ctx.agents)
    return Fail(Reason::kWrongAgent, field, " ", id, " is outside 1..", ctx.agents);
  return {};
}

Verdict CheckHeader(std::uint64_t run_id, std::uint32_t phase_index, std::uint64_t tick,
                    const StepContext& ctx) {
  if (Verdict v = CheckRun(run_id, ctx); !v) return v;
  if (Verdict v = CheckPhase(phase_index, ctx); !v) return v;
  return CheckTick(tick, ctx);
}

// A budget per sender (ChannelSettings, ChannelStats, DeliveredBatch.sender_budgets): empty,
// or one per agent of the run (agents; 0: a team of any size, 2..kMaxAgents), each in
// 0..max_budget, with `budget` their smallest (-1: not checked).
template <class Seq>
Verdict CheckSenderBudgets(const Seq& seq, int budget, int agents, int max_budget) {
  if (seq._length == 0) return {};
  if (seq._buffer == nullptr)
    return Fail(Reason::kBadValue, seq._length, " budgets per sender without a buffer");
  const bool any = agents == 0;
  if (any ? (seq._length < 2 || seq._length > msg::kMaxAgents)
          : seq._length != static_cast<std::uint32_t>(agents))
    return Fail(Reason::kTooLong, seq._length, " budgets per sender, the run has ",
                any ? std::string("2..") + std::to_string(msg::kMaxAgents) : std::to_string(agents),
                " agents");
  unsigned smallest = seq._buffer[0];
  for (std::uint32_t j = 0; j < seq._length; ++j) {
    if (static_cast<int>(seq._buffer[j]) > max_budget)
      return Fail(Reason::kBudgetOutOfRange, "budget of agent ", j + 1, ", ", seq._buffer[j],
                  ", is outside 0..", max_budget);
    smallest = std::min<unsigned>(smallest, seq._buffer[j]);
  }
  if (budget >= 0 && smallest != static_cast<unsigned>(budget))
    return Fail(Reason::kBadValue, "budget ", budget,
                " is not the smallest of the budgets per sender, ", smallest);
  return {};
}

// The entries a batch may hold: at most `per_lane` per lane of the phase, within the bound.
std::uint64_t MaxEntries(const StepContext& ctx, int per_lane, int bound) {
  const std::uint64_t lanes = ctx.lanes > 0 ? static_cast<std::uint64_t>(ctx.lanes) : 0;
  return std::min<std::uint64_t>(lanes * static_cast<std::uint64_t>(per_lane),
                                 static_cast<std::uint64_t>(bound));
}

// The sequence as a span, once its length is known to be within `max` and it has a buffer.
template <class Seq, class T = std::remove_pointer_t<decltype(std::declval<Seq&>()._buffer)>>
Verdict Entries(const Seq& seq, std::uint64_t max, std::span<const T>* out) {
  if (seq._length > max) return Fail(Reason::kTooLong, seq._length, " lane entries, at most ", max);
  if (seq._length > 0 && seq._buffer == nullptr)
    return Fail(Reason::kBadValue, seq._length, " lane entries without a buffer");
  *out = seq._length > 0 ? std::span<const T>(seq._buffer, seq._length) : std::span<const T>();
  return {};
}

Verdict CheckLane(std::size_t k, unsigned lane, const StepContext& ctx) {
  if (static_cast<int>(lane) >= ctx.lanes)
    return Fail(Reason::kLaneOutOfRange, "entry ", k, ": lane ", lane, " is outside 0..",
                ctx.lanes - 1);
  return {};
}

Verdict CheckEpisode(std::size_t k, unsigned lane, std::uint32_t episode, const StepContext& ctx) {
  if (ctx.episodes > 0 && static_cast<std::int64_t>(episode) >= ctx.episodes)
    return Fail(Reason::kBadValue, Where(k, lane), "episode ", episode, " is outside 0..",
                ctx.episodes - 1);
  return {};
}

// Observations, codes and deliveries: lane order, and a lane twice only as a truncated
// episode's final observation followed by the lane's next entry.
template <class Lane>
Verdict CheckEntryOrder(std::span<const Lane> lanes) {
  for (std::size_t k = 1; k < lanes.size(); ++k) {
    const Lane& prev = lanes[k - 1];
    const Lane& cur = lanes[k];
    if (cur.lane < prev.lane)
      return Fail(Reason::kOutOfOrder, Where(k, cur.lane), "after lane ", prev.lane);
    if (cur.lane == prev.lane && (!prev.final_observation || cur.final_observation))
      return Fail(Reason::kDuplicate, Where(k, cur.lane),
                  "the lane's second entry (only a final observation may precede its next one)");
  }
  return {};
}

// Actions and step results: each lane at most once, in increasing order.
template <class Lane>
Verdict CheckStrictOrder(std::span<const Lane> lanes) {
  for (std::size_t k = 1; k < lanes.size(); ++k) {
    if (lanes[k].lane == lanes[k - 1].lane)
      return Fail(Reason::kDuplicate, Where(k, lanes[k].lane), "the lane appears twice");
    if (lanes[k].lane < lanes[k - 1].lane)
      return Fail(Reason::kOutOfOrder, Where(k, lanes[k].lane), "after lane ", lanes[k - 1].lane);
  }
  return {};
}

Verdict CheckCode(std::size_t k, unsigned lane, unsigned code, unsigned bits, int max_bits) {
  if (static_cast<int>(bits) > max_bits)
    return Fail(Reason::kCodeOutOfRange, Where(k, lane), "width ", bits, " bits, at most ",
                max_bits);
  if (bits < 32 && code >= (1u << bits))
    return Fail(Reason::kCodeOutOfRange, Where(k, lane), "code ", code, " does not fit ", bits,
                " bits");
  return {};
}

}  // namespace

std::string_view ReasonName(Reason r) {
  switch (r) {
    case Reason::kOk:
      return "ok";
    case Reason::kWrongRun:
      return "wrong_run";
    case Reason::kWrongPhase:
      return "wrong_phase";
    case Reason::kWrongAgent:
      return "wrong_agent";
    case Reason::kStale:
      return "stale";
    case Reason::kFuture:
      return "future";
    case Reason::kTooLong:
      return "too_long";
    case Reason::kLaneOutOfRange:
      return "lane_out_of_range";
    case Reason::kCellOutOfRange:
      return "cell_out_of_range";
    case Reason::kCodeOutOfRange:
      return "code_out_of_range";
    case Reason::kActionOutOfRange:
      return "action_out_of_range";
    case Reason::kBudgetOutOfRange:
      return "budget_out_of_range";
    case Reason::kDuplicate:
      return "duplicate";
    case Reason::kOutOfOrder:
      return "out_of_order";
    case Reason::kMismatch:
      return "mismatch";
    case Reason::kBadValue:
      return "bad_value";
    case Reason::kForeignWriter:
      return "foreign_writer";
  }
  return "unknown";
}

// --- per-step traffic ------------------------------------------------------------------------

Verdict ValidateObservationLanes(std::span<const msg::ObservationLane> lanes,
                                 const StepContext& ctx) {
  if (lanes.size() > MaxEntries(ctx, 2, msg::kMaxLaneEntries))
    return Fail(Reason::kTooLong, lanes.size(), " lane entries, at most ",
                MaxEntries(ctx, 2, msg::kMaxLaneEntries));
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::ObservationLane& o = lanes[k];
    if (Verdict v = CheckLane(k, o.lane, ctx); !v) return v;
    if (!std::isfinite(o.reward))
      return Fail(Reason::kBadValue, Where(k, o.lane), "reward ", o.reward, " is not finite");
    if (o.idle && o.final_observation)
      return Fail(Reason::kBadValue, Where(k, o.lane), "both idle and a final observation");
    if (o.idle && !o.pending)
      return Fail(Reason::kBadValue, Where(k, o.lane), "idle without an outcome (pending)");
    if (o.final_observation && o.pending)
      return Fail(Reason::kBadValue, Where(k, o.lane),
                  "a final observation carries an outcome (its lane's next entry does)");
    if (!o.pending && (o.terminated || o.truncated || o.stuck))
      return Fail(Reason::kBadValue, Where(k, o.lane), "outcome flags without pending");
    if (int{o.terminated} + int{o.truncated} + int{o.stuck} > 1)
      return Fail(Reason::kBadValue, Where(k, o.lane),
                  "more than one of terminated, truncated, stuck");
    if (!o.idle) {
      if (o.cell < 1 || static_cast<int>(o.cell) > ctx.cells)
        return Fail(Reason::kCellOutOfRange, Where(k, o.lane), "cell ", o.cell, " is outside 1..",
                    ctx.cells);
      if (Verdict v = CheckEpisode(k, o.lane, o.episode, ctx); !v) return v;
    }
  }
  if (Verdict v = CheckEntryOrder(lanes); !v) return v;
  // A truncated episode's final observation and its outcome travel together (runner.h): the
  // lane's next entry carries `truncated`, and `truncated` only follows a final observation.
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::ObservationLane& o = lanes[k];
    if (o.final_observation &&
        (k + 1 == lanes.size() || lanes[k + 1].lane != o.lane || !lanes[k + 1].truncated))
      return Fail(Reason::kBadValue, Where(k, o.lane),
                  "a final observation without the truncated outcome in its lane's next entry");
    if (o.truncated && (k == 0 || lanes[k - 1].lane != o.lane || !lanes[k - 1].final_observation))
      return Fail(Reason::kBadValue, Where(k, o.lane),
                  "a truncated outcome without the lane's final observation before it");
  }
  return {};
}

Verdict ValidateObservations(const msg::ObservationBatch& b, const StepContext& ctx) {
  if (Verdict v = CheckHeader(b.run_id, b.phase_index, b.tick, ctx); !v) return v;
  if (Verdict v = CheckAgent("agent", b.agent_id, ctx); !v) return v;
  std::span<const msg::ObservationLane> lanes;
  if (Verdict v = Entries(b.lanes, MaxEntries(ctx, 2, msg::kMaxLaneEntries), &lanes); !v) return v;
  return ValidateObservationLanes(lanes, ctx);
}

Verdict ValidateCodeLanes(std::span<const msg::CodeLane> lanes, const StepContext& ctx) {
  if (lanes.size() > MaxEntries(ctx, 2, msg::kMaxLaneEntries))
    return Fail(Reason::kTooLong, lanes.size(), " lane entries, at most ",
                MaxEntries(ctx, 2, msg::kMaxLaneEntries));
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::CodeLane& c = lanes[k];
    if (Verdict v = CheckLane(k, c.lane, ctx); !v) return v;
    if (Verdict v = CheckCode(k, c.lane, c.code, c.bits, ctx.max_bits); !v) return v;
    if (Verdict v = CheckEpisode(k, c.lane, c.episode, ctx); !v) return v;
  }
  return CheckEntryOrder(lanes);
}

Verdict ValidateCodes(const msg::CodeBatch& b, const StepContext& ctx) {
  if (Verdict v = CheckHeader(b.run_id, b.phase_index, b.tick, ctx); !v) return v;
  if (Verdict v = CheckAgent("agent", b.agent_id, ctx); !v) return v;
  std::span<const msg::CodeLane> lanes;
  if (Verdict v = Entries(b.lanes, MaxEntries(ctx, 2, msg::kMaxLaneEntries), &lanes); !v) return v;
  return ValidateCodeLanes(lanes, ctx);
}

Verdict ValidateDeliveredLanes(std::span<const msg::DeliveredLane> lanes, int budget,
                               const StepContext& ctx) {
  if (lanes.size() > MaxEntries(ctx, 2, msg::kMaxLaneEntries))
    return Fail(Reason::kTooLong, lanes.size(), " lane entries, at most ",
                MaxEntries(ctx, 2, msg::kMaxLaneEntries));
  const int widest = std::min(budget, ctx.max_bits);  // min(B, C)
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::DeliveredLane& d = lanes[k];
    if (Verdict v = CheckLane(k, d.lane, ctx); !v) return v;
    if (Verdict v = CheckCode(k, d.lane, d.code, d.bits, widest); !v) return v;
    if (d.flipped > d.bits)
      return Fail(Reason::kBadValue, Where(k, d.lane), unsigned{d.flipped}, " bits flipped of ",
                  unsigned{d.bits});
    if (d.erased && (d.code != 0 || d.flipped != 0))
      return Fail(Reason::kBadValue, Where(k, d.lane), "erased, yet code ", d.code, " and ",
                  unsigned{d.flipped}, " bits flipped");
    if (Verdict v = CheckEpisode(k, d.lane, d.episode, ctx); !v) return v;
  }
  return CheckEntryOrder(lanes);
}

Verdict ValidateDelivered(const msg::DeliveredBatch& b, const StepContext& ctx) {
  if (Verdict v = CheckHeader(b.run_id, b.phase_index, b.tick, ctx); !v) return v;
  if (Verdict v = CheckAgent("agent", b.agent_id, ctx); !v) return v;
  StepContext any = ctx;  // the sender: any other agent
  any.agent_id = 0;
  if (Verdict v = CheckAgent("sender", b.sender_id, any); !v) return v;
  if (b.sender_id == b.agent_id)
    return Fail(Reason::kWrongAgent, "sender ", b.sender_id, " is the receiver itself");
  if (static_cast<int>(b.budget) > ctx.max_budget)
    return Fail(Reason::kBudgetOutOfRange, "budget ", b.budget, " is outside 0..", ctx.max_budget);
  // Every sender's budget: the run's team, and this sender's the batch's own.
  if (Verdict v = CheckSenderBudgets(b.sender_budgets, -1, ctx.agents, ctx.max_budget); !v)
    return v;
  if (b.sender_budgets._length > 0) {
    if (b.sender_id <= b.sender_budgets._length &&
        b.sender_budgets._buffer[b.sender_id - 1] != b.budget)
      return Fail(Reason::kBadValue, "budget ", b.budget, " is not sender ", b.sender_id,
                  "'s of the budgets per sender, ", b.sender_budgets._buffer[b.sender_id - 1]);
  }
  std::span<const msg::DeliveredLane> lanes;
  if (Verdict v = Entries(b.lanes, MaxEntries(ctx, 2, msg::kMaxLaneEntries), &lanes); !v) return v;
  return ValidateDeliveredLanes(lanes, b.budget, ctx);
}

Verdict ValidateActionLanes(std::span<const msg::ActionLane> lanes, const StepContext& ctx) {
  if (lanes.size() > MaxEntries(ctx, 1, msg::kMaxLanes))
    return Fail(Reason::kTooLong, lanes.size(), " lane entries, at most ",
                MaxEntries(ctx, 1, msg::kMaxLanes));
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::ActionLane& a = lanes[k];
    if (Verdict v = CheckLane(k, a.lane, ctx); !v) return v;
    if (static_cast<int>(a.action) >= ctx.actions)
      return Fail(Reason::kActionOutOfRange, Where(k, a.lane), "action ", unsigned{a.action},
                  " is outside 0..", ctx.actions - 1);
    if (Verdict v = CheckEpisode(k, a.lane, a.episode, ctx); !v) return v;
  }
  return CheckStrictOrder(lanes);
}

Verdict ValidateActions(const msg::ActionBatch& b, const StepContext& ctx) {
  if (Verdict v = CheckHeader(b.run_id, b.phase_index, b.tick, ctx); !v) return v;
  if (Verdict v = CheckAgent("agent", b.agent_id, ctx); !v) return v;
  std::span<const msg::ActionLane> lanes;
  if (Verdict v = Entries(b.lanes, MaxEntries(ctx, 1, msg::kMaxLanes), &lanes); !v) return v;
  return ValidateActionLanes(lanes, ctx);
}

Verdict ValidateStepResults(const msg::StepResultBatch& b, const StepContext& ctx) {
  if (Verdict v = CheckHeader(b.run_id, b.phase_index, b.tick, ctx); !v) return v;
  if (ctx.episodes > 0 && b.episodes_finished > static_cast<std::uint64_t>(ctx.episodes))
    return Fail(Reason::kBadValue, "episodes_finished ", b.episodes_finished,
                " exceeds K = ", ctx.episodes);
  std::span<const msg::StepResultLane> lanes;
  if (Verdict v = Entries(b.lanes, MaxEntries(ctx, 1, msg::kMaxLanes), &lanes); !v) return v;
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const msg::StepResultLane& r = lanes[k];
    if (Verdict v = CheckLane(k, r.lane, ctx); !v) return v;
    if (!std::isfinite(r.reward) || !std::isfinite(r.episode_return))
      return Fail(Reason::kBadValue, Where(k, r.lane), "reward ", r.reward, ", return ",
                  r.episode_return, ": not finite");
    if (r.done != (r.terminated || r.truncated || r.stuck))
      return Fail(Reason::kBadValue, Where(k, r.lane),
                  "done must be set exactly when terminated, truncated or stuck");
    if (Verdict v = CheckEpisode(k, r.lane, r.episode, ctx); !v) return v;
  }
  return CheckStrictOrder(lanes);
}

// --- cross checks ------------------------------------------------------------------------------

Verdict ValidateJointObservations(std::span<const msg::ObservationLane> a,
                                  std::span<const msg::ObservationLane> b) {
  if (a.size() != b.size())
    return Fail(Reason::kMismatch, "the agents' observations have ", a.size(), " and ", b.size(),
                " entries");
  for (std::size_t k = 0; k < a.size(); ++k) {
    const msg::ObservationLane& x = a[k];
    const msg::ObservationLane& y = b[k];
    const bool same = x.lane == y.lane && x.episode == y.episode && x.step == y.step &&
                      x.pending == y.pending && x.terminated == y.terminated &&
                      x.truncated == y.truncated && x.stuck == y.stuck &&
                      x.final_observation == y.final_observation && x.idle == y.idle &&
                      (!x.pending || x.reward == y.reward);
    if (!same)
      return Fail(Reason::kMismatch, Where(k, x.lane), "the agents' observations differ (lane ",
                  y.lane, ", episode ", x.episode, "/", y.episode, ", step ", x.step, "/", y.step,
                  ")");
  }
  return {};
}

Verdict ValidateDeliveredMatch(std::span<const msg::ObservationLane> own,
                               std::span<const msg::DeliveredLane> partner) {
  std::size_t k = 0;
  for (const msg::ObservationLane& o : own) {
    if (o.idle) continue;
    if (k >= partner.size())
      return Fail(Reason::kMismatch, "the partner's codes stop at entry ", k, " (lane ", o.lane,
                  " has no code)");
    const msg::DeliveredLane& d = partner[k];
    if (d.lane != o.lane || d.episode != o.episode || d.step != o.step ||
        d.final_observation != o.final_observation)
      return Fail(Reason::kMismatch, Where(k, d.lane), "the partner's code is for lane ", d.lane,
                  " episode ", d.episode, " step ", d.step, ", the observation for lane ", o.lane,
                  " episode ", o.episode, " step ", o.step);
    ++k;
  }
  if (k != partner.size())
    return Fail(Reason::kMismatch, partner.size(), " partner codes for ", k, " observations");
  return {};
}

Verdict ValidateActionsMatch(std::span<const msg::ObservationLane> observations,
                             std::span<const msg::ActionLane> actions) {
  std::size_t k = 0;
  for (const msg::ObservationLane& o : observations) {
    if (o.idle || o.final_observation) continue;
    if (k >= actions.size())
      return Fail(Reason::kMismatch, "no action for lane ", o.lane, " (", actions.size(),
                  " actions)");
    const msg::ActionLane& a = actions[k];
    if (a.lane != o.lane || a.episode != o.episode || a.step != o.step)
      return Fail(Reason::kMismatch, Where(k, a.lane), "action for lane ", a.lane, " episode ",
                  a.episode, " step ", a.step, ", expected lane ", o.lane, " episode ", o.episode,
                  " step ", o.step);
    ++k;
  }
  if (k != actions.size())
    return Fail(Reason::kMismatch, actions.size(), " actions for ", k, " lanes that act");
  return {};
}

// --- control and monitoring ------------------------------------------------------------------

Verdict ValidatePhaseControl(const msg::PhaseControl& c, const PhaseControlContext& ctx) {
  if (c.run_id == 0) return Fail(Reason::kWrongRun, "run 0 is never used");
  if (ctx.run_id != 0 && c.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", c.run_id, ", expected ", ctx.run_id);
  if (ctx.have_phase && c.phase_index <= ctx.last_phase)
    return Fail(Reason::kStale, "phase ", c.phase_index, " is not after phase ", ctx.last_phase);
  const long long kind = EnumValue(c.kind);
  if (kind < saic_msg_PHASE_NONE || kind > saic_msg_PHASE_DONE)
    return Fail(Reason::kBadValue, "phase kind ", kind, " is unknown");
  const long long scheme = EnumValue(c.scheme);
  if (!KnownScheme(scheme)) return Fail(Reason::kBadValue, "scheme ", scheme, " is unknown");
  if (!Terminated(c.config)) return Fail(Reason::kBadValue, "config name is not terminated");
  if (kind == saic_msg_PHASE_DONE) return {};
  if (c.episodes < 1 ||
      c.episodes > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    return Fail(Reason::kBadValue, "episodes ", c.episodes, " is outside 1..2^63-1");
  if (c.lanes < 1 || static_cast<int>(c.lanes) > ctx.max_lanes)
    return Fail(Reason::kLaneOutOfRange, "lanes ", c.lanes, " is outside 1..", ctx.max_lanes);
  if (static_cast<int>(c.bits) > ctx.max_bits)
    return Fail(Reason::kCodeOutOfRange, "bits ", unsigned{c.bits}, " is outside 0..",
                ctx.max_bits);
  if (c.first_tick > 0 && (c.checkpoint_every == 0 || c.first_tick % c.checkpoint_every != 0))
    return Fail(Reason::kBadValue, "first tick ", c.first_tick, " is not a checkpoint (every ",
                c.checkpoint_every, " ticks)");
  if (c.widths._length > 0) {
    const int n = static_cast<int>(c.widths._length);
    if (n < 2 || n > msg::kMaxAgents || (ctx.agents > 0 && n != ctx.agents))
      return Fail(
          Reason::kBadValue, n, " widths per sender for a team of ",
          ctx.agents > 0 ? std::to_string(ctx.agents) : "2.." + std::to_string(msg::kMaxAgents));
    const auto w = std::span(c.widths._buffer, c.widths._length);
    if (*std::max_element(w.begin(), w.end()) != c.bits)
      return Fail(Reason::kCodeOutOfRange, "the widths per sender's largest is not bits ",
                  unsigned{c.bits});
  }
  return {};
}

Verdict ValidateCodebook(const msg::Codebook& m, const CodebookContext& ctx) {
  if (m.run_id == 0) return Fail(Reason::kWrongRun, "run 0 is never used");
  if (ctx.run_id != 0 && m.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", m.run_id, ", expected ", ctx.run_id);
  if (static_cast<int>(m.agent_id) != ctx.agent_id)
    return Fail(Reason::kWrongAgent, "agent ", m.agent_id, ", expected ", ctx.agent_id);
  const long long scheme = EnumValue(m.scheme);
  if ((ctx.scheme && scheme != EnumValue(*ctx.scheme)) ||
      (ctx.bits && static_cast<int>(m.bits) != *ctx.bits)) {  // another phase's instance
    std::string asked;
    Append(asked, ctx.scheme ? std::to_string(EnumValue(*ctx.scheme)) : "any");
    Append(asked, " B = ");
    Append(asked, ctx.bits ? std::to_string(*ctx.bits) : "any");
    return Fail(Reason::kWrongPhase, "scheme ", scheme, " B = ", unsigned{m.bits},
                ", the phase has scheme ", asked);
  }
  if (!KnownScheme(scheme)) return Fail(Reason::kBadValue, "scheme ", scheme, " is unknown");
  if (static_cast<int>(m.bits) > ctx.max_bits)
    return Fail(Reason::kCodeOutOfRange, "bits ", unsigned{m.bits}, " is outside 0..",
                ctx.max_bits);
  const std::uint32_t held =
      ctx.held_version ? ctx.held_version(static_cast<msg::Scheme>(scheme), m.bits) : 0;
  if (m.version <= held) return Fail(Reason::kStale, "version ", m.version, " is not after ", held);
  if (ctx.grid != 0 ? static_cast<int>(m.grid) != ctx.grid || static_cast<int>(m.goal) != ctx.goal
                    : m.grid < 2 || m.grid > 64 || m.goal < 1 || m.goal > m.grid * m.grid)
    return Fail(Reason::kBadValue, "made for a ", m.grid, "x", m.grid, " grid with goal ", m.goal,
                ctx.grid != 0 ? ", the run has " : ", a grid is 2x2..64x64 with the goal on it",
                ctx.grid != 0 ? std::to_string(ctx.grid) + "x" + std::to_string(ctx.grid) +
                                    " with goal " + std::to_string(ctx.goal)
                              : std::string());
  const std::uint64_t cells = static_cast<std::uint64_t>(m.grid) * m.grid;
  if (m.codes._length != cells)
    return Fail(m.codes._length > cells ? Reason::kTooLong : Reason::kBadValue, m.codes._length,
                " codes for ", cells, " cells");
  if (m.codes._length > 0 && m.codes._buffer == nullptr)
    return Fail(Reason::kBadValue, m.codes._length, " codes without a buffer");
  for (std::uint32_t k = 0; k < m.codes._length; ++k)
    if (m.bits < 32 && m.codes._buffer[k] >= (1u << m.bits))
      return Fail(Reason::kCodeOutOfRange, "cell ", k + 1, ": code ", m.codes._buffer[k],
                  " does not fit ", unsigned{m.bits}, " bits");
  return {};
}

Verdict ValidateChannelSettings(const msg::ChannelSettings& s, const ChannelSettingsContext& ctx) {
  if (s.run_id != 0 && ctx.run_id != 0 && s.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", s.run_id, ", the channel carries run ", ctx.run_id);
  if (s.version <= ctx.version)
    return Fail(Reason::kStale, "version ", s.version, " is not after ", ctx.version);
  if (static_cast<int>(s.budget) > ctx.max_budget)
    return Fail(Reason::kBudgetOutOfRange, "budget ", s.budget, " is outside 0..", ctx.max_budget);
  if (Verdict v = CheckSenderBudgets(s.sender_budgets, s.budget, ctx.agents, ctx.max_budget); !v)
    return v;
  if (!InUnit(s.erasure))
    return Fail(Reason::kBadValue, "erasure probability ", s.erasure, " is outside [0,1]");
  if (!InUnit(s.flip))
    return Fail(Reason::kBadValue, "flip probability ", s.flip, " is outside [0,1]");
  return {};
}

Verdict ValidateChannelStats(const msg::ChannelStats& s, const ChannelStatsContext& ctx) {
  if (ctx.run_id != 0 && s.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", s.run_id, ", expected ", ctx.run_id);
  if (static_cast<int>(s.budget) > ctx.max_budget)
    return Fail(Reason::kBudgetOutOfRange, "budget ", s.budget, " is outside 0..", ctx.max_budget);
  if (Verdict v = CheckSenderBudgets(s.sender_budgets, s.budget, ctx.agents, ctx.max_budget); !v)
    return v;
  if (!InUnit(s.erasure) || !InUnit(s.flip))
    return Fail(Reason::kBadValue, "probabilities ", s.erasure, ", ", s.flip, " outside [0,1]");
  if (s.settings_version == 0 && s.settings_request_id != 0)
    return Fail(Reason::kBadValue, "request ", s.settings_request_id,
                " named for the defaults (settings version 0)");
  if (s.truncated > s.messages || s.erased > s.messages || s.flipped_bits > s.bits)
    return Fail(Reason::kBadValue, "counts disagree: ", s.truncated, " truncated and ", s.erased,
                " erased of ", s.messages, " messages, ", s.flipped_bits, " flipped of ", s.bits,
                " bits");
  if (!NonNegative(s.messages_per_s) || !NonNegative(s.bits_per_s) ||
      !NonNegative(s.truncated_per_s) || !NonNegative(s.erased_per_s) ||
      !NonNegative(s.flipped_bits_per_s))
    return Fail(Reason::kBadValue, "a rate is negative or not finite");
  return {};
}

Verdict ValidateProcessStatus(const msg::ProcessStatus& s, const ProcessStatusContext& ctx) {
  if (!Terminated(s.name)) return Fail(Reason::kBadValue, "name is not terminated");
  if (s.name[0] == '\0') return Fail(Reason::kBadValue, "name is empty");
  if (!Terminated(s.detail)) return Fail(Reason::kBadValue, "detail is not terminated");
  const long long role = EnumValue(s.role);
  if (role < saic_msg_ROLE_ENVIRONMENT || role > saic_msg_ROLE_CTL)
    return Fail(Reason::kBadValue, "role ", role, " is unknown");
  const long long state = EnumValue(s.state);
  if (state < saic_msg_STATE_STARTING || state > saic_msg_STATE_FAILED)
    return Fail(Reason::kBadValue, "state ", state, " is unknown");
  const long long kind = EnumValue(s.kind);
  if (kind < saic_msg_PHASE_NONE || kind > saic_msg_PHASE_DONE)
    return Fail(Reason::kBadValue, "phase kind ", kind, " is unknown");
  if (role == saic_msg_ROLE_AGENT ? s.agent_id < 1 || static_cast<int>(s.agent_id) > ctx.agents
                                  : s.agent_id != 0)
    return Fail(Reason::kWrongAgent, "agent id ", s.agent_id, " for role ", role);
  if (!NonNegative(s.ticks_per_s))
    return Fail(Reason::kBadValue, "ticks_per_s ", s.ticks_per_s, " is negative or not finite");
  if (role == saic_msg_ROLE_AGENT ? static_cast<int>(s.bits) > ctx.max_bits : s.bits != 0)
    return Fail(Reason::kCodeOutOfRange, "bits ", unsigned{s.bits}, " for role ", role);
  if (s.drops[0] != 0)
    return Fail(Reason::kBadValue, "drops[0] = ", s.drops[0], ": ok is not a drop");
  return {};
}

Verdict ValidateProgress(const msg::Progress& p, const ProgressContext& ctx) {
  if (p.run_id == 0 || (ctx.run_id != 0 && p.run_id != ctx.run_id))
    return Fail(Reason::kWrongRun, "run ", p.run_id, ", expected ",
                ctx.run_id != 0 ? ctx.run_id : std::uint64_t{1}, ctx.run_id != 0 ? "" : " or more");
  const long long kind = EnumValue(p.kind);
  if (kind < saic_msg_PHASE_CENTRALIZED || kind > saic_msg_PHASE_GREEDY_EXECUTION)
    return Fail(Reason::kBadValue, "phase kind ", kind, " does not step");
  if (!KnownScheme(EnumValue(p.scheme)))
    return Fail(Reason::kBadValue, "scheme ", EnumValue(p.scheme), " is unknown");
  if (static_cast<int>(p.bits) > ctx.max_bits)
    return Fail(Reason::kCodeOutOfRange, "bits ", unsigned{p.bits}, " is over ", ctx.max_bits);
  if (p.episodes < 1 || p.episodes_done > p.episodes)
    return Fail(Reason::kBadValue, p.episodes_done, " of ", p.episodes, " episodes done");
  if (p.window_episodes > p.episodes_done)
    return Fail(Reason::kBadValue, p.window_episodes, " episodes ended in the window, ",
                p.episodes_done, " in all");
  if (!NonNegative(p.window_s) || !NonNegative(p.lane_steps_per_s))
    return Fail(Reason::kBadValue, "window ", p.window_s, " s or ", p.lane_steps_per_s,
                " lane-steps/s is negative or not finite");
  if (!std::isfinite(p.window_mean_return) ||
      (p.window_episodes == 0 && p.window_mean_return != 0.0))
    return Fail(Reason::kBadValue, "mean return ", p.window_mean_return, " of ", p.window_episodes,
                " episodes");
  return {};
}

Verdict ValidateResult(const msg::Result& r, const ResultContext& ctx) {
  if (r.run_id == 0 || (ctx.run_id != 0 && r.run_id != ctx.run_id))
    return Fail(Reason::kWrongRun, "run ", r.run_id, ", expected ",
                ctx.run_id != 0 ? ctx.run_id : std::uint64_t{1}, ctx.run_id != 0 ? "" : " or more");
  if (!KnownScheme(EnumValue(r.scheme)))
    return Fail(Reason::kBadValue, "scheme ", EnumValue(r.scheme), " is unknown");
  if (static_cast<int>(r.bits) > ctx.max_bits)
    return Fail(Reason::kCodeOutOfRange, "bits ", unsigned{r.bits}, " is over ", ctx.max_bits);
  if (!std::isfinite(r.objective) || !std::isfinite(r.optimum) || !(r.optimum > 0.0))
    return Fail(Reason::kBadValue, "J ", r.objective, ", J* ", r.optimum);
  const double n = r.objective / r.optimum;
  if (!std::isfinite(r.normalized) ||
      !(std::abs(r.normalized - n) <= 1e-9 * std::max(1.0, std::abs(n))))
    return Fail(Reason::kBadValue, "normalized ", r.normalized, " is not J / J* = ", n);
  return {};
}

// An unbounded sequence of `expected` values: its length checked before any value is read.
template <class Seq>
Verdict CheckCount(const char* field, const Seq& seq, std::uint64_t expected) {
  if (seq._length != expected)
    return Fail(seq._length > expected ? Reason::kTooLong : Reason::kBadValue, seq._length, " ",
                field, ", expected ", expected);
  if (seq._length > 0 && seq._buffer == nullptr)
    return Fail(Reason::kBadValue, seq._length, " ", field, " without a buffer");
  return {};
}

Verdict ValidatePhaseSummary(const msg::PhaseSummary& m, const PhaseSummaryContext& ctx) {
  if (m.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", m.run_id, ", expected ", ctx.run_id);
  if (m.phase_index != ctx.phase_index)
    return Fail(Reason::kWrongPhase, "phase ", m.phase_index, ", expected ", ctx.phase_index);
  if (static_cast<int>(m.agents) != ctx.agents || static_cast<int>(m.cells) != ctx.cells)
    return Fail(Reason::kBadValue, m.agents, " agents x ", m.cells, " cells, the run has ",
                ctx.agents, " x ", ctx.cells);
  if (ctx.episodes > 0 && m.episodes != static_cast<std::uint64_t>(ctx.episodes))
    return Fail(Reason::kBadValue, "episodes ", m.episodes, ", the phase has K = ", ctx.episodes);
  if (m.stuck_episodes > m.episodes || m.truncated_episodes > m.episodes - m.stuck_episodes)
    return Fail(Reason::kBadValue, m.stuck_episodes, " stuck and ", m.truncated_episodes,
                " truncated of ", m.episodes, " episodes");
  if (!(m.visit_tail_fraction > 0.0 && m.visit_tail_fraction <= 1.0))
    return Fail(Reason::kBadValue, "visit_tail_fraction ", m.visit_tail_fraction,
                " is outside (0,1]");
  const std::uint64_t n =
      static_cast<std::uint64_t>(ctx.agents) * static_cast<std::uint64_t>(ctx.cells);
  if (Verdict v = CheckCount("visits", m.visits, n); !v) return v;
  for (std::uint32_t k = 0; k < m.visits._length; ++k)
    if (!NonNegative(m.visits._buffer[k]))
      return Fail(Reason::kBadValue, "visits[", k, "] = ", m.visits._buffer[k],
                  " is negative or not finite");
  return {};
}

Verdict ValidateQTable(const msg::QTable& t, const QTableContext& ctx) {
  if (t.run_id != ctx.run_id)
    return Fail(Reason::kWrongRun, "run ", t.run_id, ", expected ", ctx.run_id);
  if (t.phase_index != ctx.phase_index)
    return Fail(Reason::kWrongPhase, "phase ", t.phase_index, ", expected ", ctx.phase_index);
  if (static_cast<int>(t.agent_id) != ctx.agent_id)
    return Fail(Reason::kWrongAgent, "agent ", t.agent_id, ", expected ", ctx.agent_id);
  const long long scheme = EnumValue(t.scheme);
  if (scheme != EnumValue(ctx.scheme) || static_cast<int>(t.bits) != ctx.bits)
    return Fail(Reason::kWrongPhase, "scheme ", scheme, " B = ", unsigned{t.bits},
                ", the phase has scheme ", EnumValue(ctx.scheme), " B = ", ctx.bits);
  if (static_cast<int>(t.num_actions) != ctx.actions)
    return Fail(Reason::kBadValue, t.num_actions, " actions, expected ", ctx.actions);
  if (ctx.received_codes > 0 ? static_cast<int>(t.received_codes) != ctx.received_codes
                             : t.received_codes < 1)
    return Fail(Reason::kBadValue, t.received_codes, " received codes, expected ",
                ctx.received_codes > 0 ? ctx.received_codes : 1);
  const std::uint64_t states = static_cast<std::uint64_t>(ctx.cells) * t.received_codes;
  if (t.num_states != states)
    return Fail(Reason::kBadValue, t.num_states, " states, expected ", ctx.cells, " cells x ",
                t.received_codes, " codes = ", states);
  const std::uint64_t n = states * t.num_actions;
  if (Verdict v = CheckCount("q values", t.q, n); !v) return v;
  if (Verdict v = CheckCount("visit counts", t.visits, n); !v) return v;
  for (std::uint32_t k = 0; k < t.q._length; ++k)
    if (!std::isfinite(t.q._buffer[k]))
      return Fail(Reason::kBadValue, "q[", k, "] = ", t.q._buffer[k], " is not finite");
  for (std::uint32_t k = 0; k < t.visits._length; ++k)
    if (!NonNegative(t.visits._buffer[k]))
      return Fail(Reason::kBadValue, "visits[", k, "] = ", t.visits._buffer[k],
                  " is negative or not finite");
  return {};
}

// --- DropCounter -------------------------------------------------------------------------------

bool DropCounter::Count(Reason r, Clock::time_point now) {
  if (r == Reason::kOk) return false;
  Slot& s = slots_[Index(r)];
  ++s.total;
  if (s.logged && now - s.last_line < interval_) return false;
  s.at_last_line = s.line_total;
  s.line_total = s.total;
  s.last_line = now;
  s.logged = true;
  return true;
}

std::uint64_t DropCounter::total() const {
  std::uint64_t n = 0;
  for (const Slot& s : slots_) n += s.total;
  return n;
}

std::uint64_t DropCounter::since_last_line(Reason r) const {
  const Slot& s = slots_[Index(r)];
  return s.total - s.at_last_line;
}

std::string DropCounter::Describe(Reason r) const {
  const Slot& s = slots_[Index(r)];
  std::string out(ReasonName(r));
  if (s.total <= 1) return out + ": first drop";
  Append(out, ": ");
  Append(out, since_last_line(r));
  Append(out, " since the last line, ");
  Append(out, s.total);
  Append(out, " in all");
  return out;
}

std::string DropCounter::Summary() const {
  std::string out;
  for (int i = 1; i < kNumReasons; ++i) {
    const Slot& s = slots_[static_cast<std::size_t>(i)];
    if (s.total == 0) continue;
    if (!out.empty()) out += ", ";
    out += ReasonName(static_cast<Reason>(i));
    Append(out, " ");
    Append(out, s.total);
  }
  return out.empty() ? "none" : out;
}

}  // namespace saic::dds
