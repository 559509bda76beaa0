// The plan of a run: which phases a scheme runs, in which order, with which learner rules,
// over which channel, which codebooks each needs, and how the result is assembled from what
// they learned. One plan per scheme (made from the table in scheme.h), executed alike by
// saic-lab (train in order with Execute; sweep, impairments and the other studies as parallel
// tasks over the plans' phases) and by the DDS coordinator (Execute, its phases run as
// processes). Neither decides on its own what a scheme needs.
//
// The phases of a scheme S at width B (rendezvous-spec.md section 3):
//   1. the centralized phase, when S reports the centralized policy or makes its codebooks
//      from the learned centralized Q (SAIC, pac; not with q_source EXACT, which uses Q*);
//   2. the full-information phase, when S reports it or makes its codebooks from its visits
//      (CIC's Lloyd-Max);
//   3. a decentralized phase per width combination of the run (the rate set's other widths,
//      the result's last), each with the codebooks of S at its senders' widths;
//   4. greedy execution, when a rate set is trained for switching at run time.
// Codebooks are made as soon as what they are made from exists: before any phase when that is
// nothing (q_source EXACT, nocomm), otherwise right before their decentralized phase.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "saic/channel_model.h"
#include "saic/experiment.h"
#include "saic/learner.h"
#include "saic/scheme.h"
#include "saic/streams.h"

namespace saic {

enum class PhaseKind { kCentralized, kFullInformation, kDecentralized, kGreedyExecution };
// "centralized", "full_information", "decentralized", "greedy_execution".
const char* PhaseKindName(PhaseKind kind);

struct PlannedPhase {
  PhaseKind kind = PhaseKind::kCentralized;
  Scheme scheme = Scheme::kCentralized;  // the scheme whose phase it is
  int bits = 0;  // its codebooks' width B (0: a scheme whose policy does not depend on B)
  std::uint64_t purpose = 0;  // its streams (streams.h)
  std::string name;           // for logs: "centralized", "saic/b2", "saic/b0-2", "nocomm", ...
  ChannelParams channel;      // what it runs over: B = C, a perfect channel for full information
  bool result = false;        // its policy is the run's result
  // Per sender B_i where they differ (then `bits` is their largest, and the channel's budget);
  // empty: every sender at `bits`.
  std::vector<int> widths;
  // The team it runs with: 0, the run's K; 2, ESAIC's shortcut (codebook { from_agents: 2 }):
  // a phase that only makes codebooks runs in the 2-agent task (Experiment::codebook_task()),
  // the very phase of a 2-agent run.
  int agents = 0;
};

// The width of each of a phase's `agents` senders (a scheme without B: 1, which its codebooks
// ignore).
std::vector<int> WidthsOf(const PlannedPhase& phase, int agents);

PlannedPhase CentralizedPhase();
PlannedPhase FullInformationPhase();
// The decentralized phase of `scheme` at width `bits` (ignored for schemes without B).
PlannedPhase DecentralizedPhase(Scheme scheme, int bits);
// The same with a width per sender (0..16, one at least 1; all alike: the phase above). The
// phase is named by the widths in sender order ("saic/b0-2") and so are its streams.
PlannedPhase DecentralizedPhase(Scheme scheme, std::span<const int> widths);
PlannedPhase GreedyExecutionPhase(Scheme scheme, int top_bits);

struct Plan {
  Scheme scheme = Scheme::kCentralized;
  int bits = 0;             // the result's width (0 for a scheme whose policy does not depend on B)
  std::vector<int> widths;  // the result's widths per sender where they differ (PlannedPhase)
  std::vector<PlannedPhase> phases;  // in the order they run
  bool Has(PhaseKind kind) const;
  // The result's phase.
  const PlannedPhase& Result() const;
  // Whether a width's codebooks are made from nothing a phase learns (made before any phase).
  bool CodebooksNeedNoPhase() const { return codebooks_need_no_phase; }
  bool codebooks_need_no_phase = false;
};

// The plan of one run of `scheme`: its result at width `bits` (1..16; ignored for schemes
// without B), the other widths of `rate_set` trained before it for switching at run time, then
// greedy execution if `greedy_execution` (with a non-empty rate set). q_source decides whether
// SAIC's and pac's codebooks need the centralized phase.
Plan MakePlan(Scheme scheme, QSource q_source, int bits, const std::vector<int>& rate_set = {},
              bool greedy_execution = false);
// The same with a width per sender (DecentralizedPhase above: the result's `widths`, one value
// or K) and a rate set of width combinations (each one value for every sender or K): the
// combinations of one width for all first (ascending), then the others in the order given, the
// result's last. Greedy execution starts at the largest width of them all.
Plan MakePlan(Scheme scheme, QSource q_source, std::span<const int> widths,
              std::span<const std::vector<int>> rate_set = {}, bool greedy_execution = false);
// With a run's parameters: q_source, and ESAIC's shortcut where they ask for it (the phases that
// only make codebooks then run with two agents, PlannedPhase::agents).
Plan MakePlan(Scheme scheme, const ExperimentParams& params, int bits,
              const std::vector<int>& rate_set = {}, bool greedy_execution = false);
Plan MakePlan(Scheme scheme, const ExperimentParams& params, std::span<const int> widths,
              std::span<const std::vector<int>> rate_set = {}, bool greedy_execution = false);

// The learner rules of a phase kind (the centralized, full-information or decentralized ones;
// greedy execution learns nothing and gets the decentralized ones).
const LearnerParams& LearnerOf(const ExperimentParams& params, PhaseKind kind);
// The fraction of a phase's episodes whose cell visits are counted: the centralized phase's
// give the EMPIRICAL p of eq. 14, the others' CIC's Lloyd-Max distribution.
double VisitTailOf(const ExperimentParams& params, PhaseKind kind);

// The deterministic greedy policy of a learned table: one action per state, ties broken by the
// phase's extraction stream of `agent` (0-based; 0 for the centralized learner) under the
// table's tie rule. Every process and tool extracts policies with this, so a policy is the same
// wherever it is extracted.
std::vector<int> GreedyPolicyOf(const TabularQ& table, std::uint64_t seed, std::uint64_t purpose,
                                int agent);
// The same for a table of values from a file or the wire (q[state * actions + action]).
std::vector<int> GreedyPolicyOf(const std::vector<double>& q, int num_actions,
                                const LearnerParams& rules, std::uint64_t seed,
                                std::uint64_t purpose, int agent);

// What a plan's phases learned.
struct PlanRuns {
  std::optional<CentralizedRun> centralized;
  std::optional<DecentralizedRun> full_information;
  std::map<std::string, DecentralizedRun> decentralized;  // by phase name ("pac/b1", "nocomm")
};

// The result of a run, from its plan and what its phases learned.
struct Outcome {
  double objective = 0.0;       // exact J of the result phase's greedy policy
  std::int64_t lane_steps = 0;  // every learning phase's (phase 1 and the result's phase 2)
  // The mean return of the last 15% of the result phase's training episodes (the paper's
  // measure), where the phase recorded its returns.
  std::optional<double> training_return;
};
Outcome OutcomeOf(const Plan& plan, const PlanRuns& runs);
// The same from the runs at hand (null where the plan has no such phase; `result_run` is the
// decentralized phase at the result's width).
Outcome OutcomeOf(const Plan& plan, const CentralizedRun* centralized,
                  const DecentralizedRun* full_information, const DecentralizedRun* result_run);
// The mean return of the last 15% of a phase's episodes (the paper's training measure).
double TrainingReturn(const PhaseRecord& record);

// How the phases of a plan run: in this process (saic-lab) or as DDS processes (the
// coordinator). Execute calls these in the plan's order.
class PlanExecutor {
 public:
  virtual ~PlanExecutor() = default;
  // The codebooks of one width, with the per-cell values they were made from (eq. 14; empty
  // for codebooks not made from values); once per width, before its phase.
  virtual void Codebooks(const PlannedPhase& phase, std::span<const Codebook> codebooks,
                         std::span<const std::vector<double>> values) = 0;
  // After the codebooks that need no phase, before the first phase.
  virtual void Begin() {}
  virtual CentralizedRun RunCentralized(const PlannedPhase& phase) = 0;
  virtual DecentralizedRun RunFullInformation(const PlannedPhase& phase) = 0;
  virtual DecentralizedRun RunDecentralized(const PlannedPhase& phase,
                                            std::span<const Codebook> codebooks) = 0;
  virtual void RunGreedyExecution(const PlannedPhase& phase) = 0;
  // Once the result's phase is over (before greedy execution).
  virtual void ResultReady(const Plan& plan, const PlanRuns& runs) { (void)plan, (void)runs; }
};

// Runs the plan's phases in order, making each width's codebooks when their inputs exist.
PlanRuns Execute(const Plan& plan, const Experiment& experiment, PlanExecutor& executor);

}  // namespace saic
