// Checks of received samples against the run they are meant for (protocol layer), as pure
// functions: no DDS call, no state, no allocation unless the sample is rejected.
//
// Every sample that arrives over DDS is input from outside (style lesson 5): a process never
// trusts its fields. Validate*(sample, context) returns a Verdict: ok, or a Reason and a short
// text naming the field and the values, e.g. "lane 9 of entry 3 is outside 0..7". A process
// drops a rejected sample and counts it in a DropCounter, which says when a log line is due
// (the first drop of each reason, then at most one summary line per reason and interval), so a
// flood of bad samples cannot flood the log.
//
// The per-step batches (idl/saic_topics.idl) are checked against a StepContext: the run and
// phase in effect (PhaseControl), the reader's own agent id, the number of lanes, cells,
// agents and episodes, the widest code, the largest budget and the ticks accepted. Per batch:
//   * run_id, phase_index, agent_id (sender_id) as expected; tick within the window;
//   * the sequence length within its IDL bound and what the phase allows (a lane appears at
//     most twice in observations, codes and deliveries: a truncated episode's final
//     observation first, then its next entry; at most once in actions and step results);
//   * lanes in order (kOutOfOrder) and not repeated (kDuplicate); every lane < L;
//   * cells in 1..N*N for entries that carry one; codes in [0, 2^bits) with bits <= the widest
//     code (and <= the budget when delivered); actions in 0..4; episodes < K;
//   * rewards and returns finite; flags consistent (outcome flags only with pending, done
//     exactly when terminated, truncated or stuck, an erased code is 0 with no bit flipped, a
//     final observation immediately followed by its lane's entry with the truncated outcome,
//     and a truncated outcome only there).
// The cross checks compare two batches of one step: both agents' observations (the
// coordinator), the partner's deliveries against one's own observations (an agent), and the
// actions against the observations they answer (the environment).
// The control and monitoring types have their own small contexts (run, last phase or version,
// codebook instance, budget range), and so have the end-of-phase reports (PhaseSummary, QTable:
// the run's phase, cells and table shape, so that an unbounded sequence's length is checked
// against what is expected before any element is read).
//
// Enum fields are read as the wire's 32-bit signed integers (memcpy), so a value outside the
// enumeration (a bad or hostile writer) is reported with its value, never loaded as the enum
// (undefined behaviour in C++). Cyclone's deserializer already refuses unknown enum values,
// booleans other than 0 and 1, sequences over their bound and unterminated strings (0.10.2);
// these checks do not rely on it, and fuzz/ exercises them with every value.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "saic/dds/types.h"
#include "saic/scheme.h"

namespace saic::dds {

// Why a sample was rejected. kOk is not a drop.
enum class Reason : std::uint8_t {
  kOk,
  kWrongRun,          // run_id is not the run's
  kWrongPhase,        // phase_index is not the phase in effect
  kWrongAgent,        // agent_id / sender_id is not the expected one, or outside 1..agents
  kStale,             // tick before the window, phase or version not newer than the last
  kFuture,            // tick after the window
  kTooLong,           // a sequence longer than its IDL bound or than the phase allows
  kLaneOutOfRange,    // lane >= L
  kCellOutOfRange,    // cell outside 1..N*N
  kCodeOutOfRange,    // code >= 2^bits, or bits wider than allowed
  kActionOutOfRange,  // action outside 0..4
  kBudgetOutOfRange,  // channel budget outside 0..max
  kDuplicate,         // a lane (or lane entry) repeated within a batch
  kOutOfOrder,        // lanes not in increasing order
  kMismatch,          // two batches of one step disagree (lanes, episodes, steps, flags)
  kBadValue,          // any other field outside its range: NaN, unknown enum, flags, strings
  kForeignWriter,     // written by a participant that is not one of the run's (saic/dds/pin.h)
};
inline constexpr int kNumReasons = static_cast<int>(Reason::kForeignWriter) + 1;
// ProcessStatus.drops has one count per Reason, indexed by its value.
static_assert(kNumReasons == msg::kDropReasons);

// A Scheme value on the wire names a row of the core's scheme table (saic/scheme.h), whose
// order the IDL's enum follows.
inline bool KnownScheme(long long value) {
  return value >= 0 && value < static_cast<long long>(kSchemes.size());
}

// "ok", "wrong_run", "wrong_phase", ... (for logs and counters).
std::string_view ReasonName(Reason r);

// The outcome of one check: ok, or why not with a short text naming the field and values.
struct [[nodiscard]] Verdict {
  Reason reason = Reason::kOk;
  std::string text;

  bool ok() const { return reason == Reason::kOk; }
  explicit operator bool() const { return ok(); }
  static Verdict Ok() { return {}; }
};

// The ticks a reader accepts: first..last, inclusive.
struct TickWindow {
  std::uint64_t first = 0;
  std::uint64_t last = std::numeric_limits<std::uint64_t>::max();

  static TickWindow Exactly(std::uint64_t tick) { return {tick, tick}; }
  // `tick` and up to `ahead` ticks after it (readers that keep early samples of their phase).
  static TickWindow From(std::uint64_t tick, std::uint64_t ahead) {
    const std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
    return {tick, ahead > max - tick ? max : tick + ahead};
  }
  static TickWindow Any() { return {}; }
};

// What a per-step batch is checked against; a process fills it once per phase (and sets
// `ticks` per step).
struct StepContext {
  std::uint64_t run_id = 0;       // PhaseControl.run_id of the run
  std::uint32_t phase_index = 0;  // PhaseControl.phase_index of the phase in effect
  int agent_id = 0;               // the batch's agent_id must be this; 0: any of 1..agents
  int agents = 2;                 // agent ids are 1..agents (the paper's team: 2)
  int lanes = 1;                  // L of the phase: lanes are 0..L-1
  int cells = 0;                  // N * N: cells on the wire are 1..cells
  std::int64_t episodes = 0;      // K of the phase: episodes are 0..K-1; 0: not checked
  int actions = 5;                // actions are 0..actions-1 (ActionLane: 0 right .. 4 stay)
  int max_bits = 16;              // widest code width B (the core's codebooks: 0..16)
  int max_budget = 30;            // largest channel budget C (ChannelParams: 0..30)
  TickWindow ticks;               // ticks accepted
};

// --- per-step traffic ------------------------------------------------------------------------

// Environment -> agent (and the coordinator in the centralized phase). An idle entry carries
// no cell; a final observation carries no outcome (its lane's next entry does).
Verdict ValidateObservations(const msg::ObservationBatch& b, const StepContext& ctx);
// The lane entries alone (for entries kept from a sample whose header was checked earlier).
Verdict ValidateObservationLanes(std::span<const msg::ObservationLane> lanes,
                                 const StepContext& ctx);
// Agent -> channel.
Verdict ValidateCodes(const msg::CodeBatch& b, const StepContext& ctx);
Verdict ValidateCodeLanes(std::span<const msg::CodeLane> lanes, const StepContext& ctx);
// Channel -> agent: ctx.agent_id is the receiver; the sender must be another agent. Budgets
// per sender none or one per agent (ctx.agents), each in range, the sender's the batch's
// budget.
Verdict ValidateDelivered(const msg::DeliveredBatch& b, const StepContext& ctx);
Verdict ValidateDeliveredLanes(std::span<const msg::DeliveredLane> lanes, int budget,
                               const StepContext& ctx);
// Agent (or the coordinator) -> environment.
Verdict ValidateActions(const msg::ActionBatch& b, const StepContext& ctx);
Verdict ValidateActionLanes(std::span<const msg::ActionLane> lanes, const StepContext& ctx);
// Environment -> all. ctx.agent_id is not used.
Verdict ValidateStepResults(const msg::StepResultBatch& b, const StepContext& ctx);

// --- cross checks of one step ------------------------------------------------------------------

// Both agents' observations of one step (the coordinator's joint state): the same entries in
// the same order, with the same lane, episode, step, flags and reward; only the cells differ.
Verdict ValidateJointObservations(std::span<const msg::ObservationLane> a,
                                  std::span<const msg::ObservationLane> b);
// The partner's delivered codes against one's own observations of the step: one delivery per
// non-idle observation entry, in order, with the same lane, episode, step and final flag.
Verdict ValidateDeliveredMatch(std::span<const msg::ObservationLane> own,
                               std::span<const msg::DeliveredLane> partner);
// An agent's actions against the observations it was sent: one action per entry that expects
// one (neither idle nor a final observation), in order, with the same lane, episode and step.
Verdict ValidateActionsMatch(std::span<const msg::ObservationLane> observations,
                             std::span<const msg::ActionLane> actions);

// --- control and monitoring ------------------------------------------------------------------

struct PhaseControlContext {
  std::uint64_t run_id = 0;      // the run followed; 0: none yet (any run but 0)
  bool have_phase = false;       // a phase was accepted before:
  std::uint32_t last_phase = 0;  //   phase indexes up to this one are stale
  int max_bits = 16;
  int max_lanes = msg::kMaxLanes;
  int agents = 0;  // K, the team's agents (0: any team)
};
// Known kind and scheme, run_id != 0, a newer phase; unless PHASE_DONE: episodes >= 1, lanes
// in 1..max_lanes, bits <= max_bits, first_tick 0 or a multiple of checkpoint_every, widths
// empty or one per agent (K) with bits their largest; config NUL-terminated.
Verdict ValidatePhaseControl(const msg::PhaseControl& c, const PhaseControlContext& ctx);

struct CodebookContext {
  std::uint64_t run_id = 0;  // the run; 0: any run (a watcher; run 0 itself is never used)
  int agent_id = 1;          // the reader's own agent id
  // The instance one phase asks for: its scheme and B. Unset: any known scheme, any B up to
  // max_bits (an agent keeps every width of a rate set as it comes: the coordinator may
  // publish them all before their phases).
  std::optional<msg::Scheme> scheme;
  std::optional<int> bits;
  // The version held of the sample's instance, asked with its scheme and B once both passed;
  // only newer ones are accepted. Unset: none held (any version but 0).
  std::function<std::uint32_t(msg::Scheme scheme, int bits)> held_version;
  int grid = 0;  // N of the run's grid; 0: any grid of 2..64 (a watcher without the config)
  int goal = 0;  // the run's goal cell, 1-based (with grid 0: any cell of the sample's grid)
  int max_bits = 16;
};
// The instance asked for: the run, the agent, the scheme and B asked for (another scheme or B
// is kWrongPhase: with a rate set every B has its instance) or any known ones, B <= max_bits, a
// newer version than held (else kStale), the run's grid and goal, N*N codes each in
// [0, 2^bits).
Verdict ValidateCodebook(const msg::Codebook& m, const CodebookContext& ctx);

struct ChannelSettingsContext {
  std::uint64_t run_id = 0;   // the current run; 0: none yet (settings for any run pass)
  std::uint32_t version = 0;  // the newest version applied or pending; only newer pass
  int max_budget = 30;
  int agents = 0;  // the run's team (budgets per sender: one each); 0: any of 2..kMaxAgents
};
// run_id 0 (whatever run) or the current run, a newer version, budget in 0..max_budget,
// budgets per sender none or one per agent, each in 0..max_budget and `budget` their
// smallest, erasure and flip probabilities finite and in [0, 1]. Any request_id (the setter's;
// 0 names none).
Verdict ValidateChannelSettings(const msg::ChannelSettings& s, const ChannelSettingsContext& ctx);

struct ChannelStatsContext {
  std::uint64_t run_id = 0;  // the run watched; 0: any
  int max_budget = 30;
  int agents = 0;  // the run's team (budgets per sender: one each); 0: any of 2..kMaxAgents
};
// The run, budget in range (and the budgets per sender as ChannelSettings'), probabilities in [0,
// 1], no request id with the defaults (settings version 0), counts consistent (truncated and erased
// <= messages), rates finite and >= 0.
Verdict ValidateChannelStats(const msg::ChannelStats& s, const ChannelStatsContext& ctx);

struct ProcessStatusContext {
  int agents = 4;  // (kMaxAgents: a status reader need not know the run's team)
  int max_bits = 16;
};
// A non-empty NUL-terminated name, known role, state and kind, agent_id in 1..agents for an
// agent and 0 otherwise, ticks_per_s finite and >= 0, detail NUL-terminated, bits <= max_bits
// for an agent and 0 otherwise (kCodeOutOfRange), no drops counted as ok (drops[0] = 0).
Verdict ValidateProcessStatus(const msg::ProcessStatus& s, const ProcessStatusContext& ctx);

struct ProgressContext {
  std::uint64_t run_id = 0;  // the run watched; 0: any (run 0 itself is never used)
  int max_bits = 16;
};
// The run (never 0), a phase kind that steps (centralized .. greedy execution), a known scheme,
// bits <= max_bits, K >= 1 with episodes_done <= K and window_episodes <= episodes_done,
// window_s and lane_steps_per_s finite and >= 0, window_mean_return finite and 0 without
// episodes in the window.
Verdict ValidateProgress(const msg::Progress& p, const ProgressContext& ctx);

struct ResultContext {
  std::uint64_t run_id = 0;  // the run watched; 0: any (run 0 itself is never used)
  int max_bits = 16;
};
// The run (never 0), a known scheme, bits <= max_bits, J finite, J* finite and > 0, and
// normalized = J / J* (to 1e-9 relative).
Verdict ValidateResult(const msg::Result& r, const ResultContext& ctx);

struct PhaseSummaryContext {
  std::uint64_t run_id = 0;
  std::uint32_t phase_index = 0;  // the phase it must account for
  int agents = 2;
  int cells = 0;              // N * N
  std::int64_t episodes = 0;  // K of the phase; 0: not checked
};
// The run and phase asked for, the run's agents and cells, K episodes of which at most all
// ended by the stuck rule or the step cap, a tail fraction in (0, 1], agents * cells visit
// counts (checked before any is read: the sequence is unbounded), each finite and >= 0.
Verdict ValidatePhaseSummary(const msg::PhaseSummary& m, const PhaseSummaryContext& ctx);

struct QTableContext {
  std::uint64_t run_id = 0;
  std::uint32_t phase_index = 0;              // the learning phase it ends
  int agent_id = 1;                           // the agent whose table is awaited
  msg::Scheme scheme = saic_msg_SCHEME_SAIC;  // the phase's scheme (as the agent names it)
  int bits = 1;                               // B of that agent's codebook in the phase
  int cells = 0;                              // N * N
  int received_codes = 0;                     // the partner's codes it tells apart; 0: any >= 1
  int actions = 5;
};
// The instance asked for (run, phase, agent; another scheme or B is kWrongPhase), num_actions,
// received_codes, num_states = cells * received_codes, and num_states * num_actions values in
// q and in visits (checked before any is read: the sequences are unbounded); q finite, visits
// finite and >= 0.
Verdict ValidateQTable(const msg::QTable& t, const QTableContext& ctx);

// --- counting drops ----------------------------------------------------------------------------

// Counts dropped samples per reason and says when a log line is due: for the first drop of a
// reason, then for the first drop at least `interval` after that reason's previous line. Not
// thread-safe (each process drains its readers on one thread).
//
//   if (Verdict v = ValidateActions(a, ctx); !v.ok()) {
//     if (drops.Count(v.reason)) spdlog::warn("dropped actions: {} ({})", v.text,
//     drops.Describe(v.reason)); return;
//   }
class DropCounter {
 public:
  using Clock = std::chrono::steady_clock;

  explicit DropCounter(Clock::duration interval = std::chrono::seconds(10)) : interval_(interval) {}

  // Counts one drop; true when a log line for `r` is due now. kOk is not counted.
  bool Count(Reason r, Clock::time_point now = Clock::now());

  std::uint64_t count(Reason r) const { return slots_[Index(r)].total; }
  std::uint64_t total() const;
  // Drops of `r` since the line before the latest one was due: right after Count() returned
  // true, the drops this line reports (1 for the first line).
  std::uint64_t since_last_line(Reason r) const;
  // For the log line: "stale: first drop" or "stale: 57 since the last line, 58 in all".
  std::string Describe(Reason r) const;
  // Every reason with drops, "stale 58, wrong_phase 3" ("none" without drops): for the line a
  // process writes at the end of a phase, so nothing counted goes unreported.
  std::string Summary() const;

 private:
  struct Slot {
    std::uint64_t total = 0;
    std::uint64_t line_total = 0;    // total when the latest line was due (its drop included)
    std::uint64_t at_last_line = 0;  // total when the line before it was due
    Clock::time_point last_line{};
    bool logged = false;
  };
  static std::size_t Index(Reason r) { return static_cast<std::size_t>(r); }

  Clock::duration interval_;
  std::array<Slot, kNumReasons> slots_{};
};

}  // namespace saic::dds
