// saic-coordinator: runs one experiment (one scheme, one B, one seed) over DDS from the same
// protobuf config as saic-lab, and writes the same result files as `saic-lab train`.
//
// How phase 1 travels: the environment publishes every agent's observations as usual; the
// coordinator reads every agent's batches (it subscribes in every agent partition), is the
// centralized learner (the core's CentralizedTeam), and answers with one ActionBatch per agent
// id, which the environment reads exactly as it reads the agents' own. The agents sit the phase
// out. (CIC's phase 1 is instead a full-information phase that the agents run themselves.)
// Then the coordinator computes the codebooks (SAIC's k-median, CIC's Lloyd from the tail
// visits the environment reports in its PhaseSummary, or pac), publishes them (reliable,
// transient-local: a late or restarted agent gets them) and starts phase 2, in which the agents
// learn and act on their own. At the end each agent publishes its Q-table (saic_qtable; no
// shared file system needed); the coordinator extracts the greedy policies exactly as saic-lab
// does, evaluates them exactly and writes result.{pb,json}.
#pragma once

#include <functional>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "saic/dds/node.h"
#include "saic/dds/pin.h"
#include "saic/plan.h"
#include "saic/runner.h"

namespace saic::dds {

struct CoordinatorOptions {
  int domain = 0;
  std::string config;
  int agents = 0;  // K, the agents of the team (0: the config's)
  std::string out;
  Scheme scheme = Scheme::kPac;
  int bits = 1;
  std::uint64_t seed = 1;
  std::int64_t episodes = 0;  // 0: the config's
  int lanes = 0;              // 0: the config's
  std::uint64_t run_id = 1;
  // The rate set: train phase 2 for every B in it (each for all senders) and for every width
  // combination of the config (communication { combinations }), then run greedy execution for
  // greedy_episodes with the agents switching combination as the channel's budgets change.
  std::vector<int> rate_set;
  std::int64_t greedy_episodes = 20000;
  std::chrono::milliseconds timeout{30000};
  // A process whose status lost liveliness may come back within this (a network cut of a few
  // seconds); after it the coordinator names it and ends the run (or, resumable, waits).
  std::chrono::milliseconds grace{5000};
  // Resumable runs: every process checkpoints into its part of this folder (each process is
  // given the folder; across hosts, each its own) every checkpoint_every ticks.
  std::string checkpoint_dir;
  std::uint64_t checkpoint_every = 2000;
  // How long a lost process may take to come back (restarted) before the run is abandoned.
  std::chrono::milliseconds restart_wait{120000};
};

// Resuming. With --checkpoint-dir every phase control asks for checkpoints every
// checkpoint_every steps. When a process dies (its status lost liveliness) or comes back as a
// new incarnation (restarted), the coordinator waits for it, then holds the run: a PHASE_NONE
// control that every process takes, stopping what it did and reporting the newest checkpoint
// it holds of the phase under way. The oldest of those (everyone holds it: see
// saic/checkpoint.h) is where the phase resumes, under a new control with first_tick = it.
// The coordinator's own run state (the next control index, the finished phases' results) is
// written before each control goes out; a restarted coordinator skips the finished phases and
// holds before the first unfinished one. Because every stream, table and counter is in the
// checkpoints, the resumed run's result is identical to the uninterrupted one.
class CoordinatorNode : private PlanExecutor {
 public:
  explicit CoordinatorNode(const CoordinatorOptions& options);
  int Run();
  int resumes() const { return resumes_; }
  // The coordinator's last status: STOPPING (a signal) or FAILED, with why.
  void ReportEnd(msg::ProcessState state, const std::string& why) { status_.Report(state, why); }

 private:
  // The plan's phases as DDS phases (PlanExecutor).
  void Codebooks(const PlannedPhase& planned, std::span<const Codebook> codebooks,
                 std::span<const std::vector<double>> values) override;
  void Begin() override;
  CentralizedRun RunCentralized(const PlannedPhase& planned) override;
  // CIC's phase 1: the agents learn with the full-information code over a perfect channel.
  DecentralizedRun RunFullInformation(const PlannedPhase& planned) override;
  DecentralizedRun RunDecentralized(const PlannedPhase& planned,
                                    std::span<const Codebook> codebooks) override;
  void RunGreedyExecution(const PlannedPhase& planned) override;
  void ResultReady(const Plan& plan, const PlanRuns& runs) override;

  // Runs `body` with a new control of `phase` (index, first tick and checkpoint interval
  // filled in) and, resumable, again from the common checkpoint after each lost process.
  void Resumably(const Phase& phase, const std::function<void(const Phase&)>& body);
  // The largest checkpoint a process holds in `phase`, bytes (its learning table's values and
  // counts): the centralized phase's joint table (the coordinator's), full information's table
  // per agent; 0 for the others (small tables: the run's interval).
  std::uint64_t CheckpointBytes(const Phase& phase) const;
  std::uint64_t Hold(const Phase& phase);  // returns the tick the phase resumes from
  void SaveRunState();
  const pb::RunState::DonePhase* Done(std::uint64_t purpose) const;
  pb::RunState::DonePhase& MarkDone(std::uint64_t purpose);
  CentralizedRun CentralFrom(const Phase& phase, std::vector<double> q, std::vector<double> visits,
                             PhaseRecord rec) const;
  DecentralizedRun DecentralizedFrom(const PlannedPhase& planned, const Phase& phase,
                                     std::span<const Codebook> codebooks,
                                     const pb::RunState::DonePhase& done) const;
  void RecordTables(pb::RunState::DonePhase& done, const DecentralizedRun& run) const;

  // ESAIC's shortcut (codebook { from_agents: 2 }): the phases that only make codebooks are
  // those of the 2-agent task, a design step no agent process of the run takes part in; the
  // coordinator runs them in-process (Experiment::codebook_task()), exactly as saic-lab does.
  CentralizedRun CodebookTaskCentralized(const PlannedPhase& planned);
  CentralizedRun CentralizedPhaseOf(const Phase& def);       // from the run state, or run resumably
  CentralizedRun RunCentralizedControl(const Phase& phase);  // one control of it
  void StartPhase(const Phase& phase);
  // Waits for the environment's end of the phase and returns its account (PhaseSummary).
  PhaseRecord AwaitPhaseEnd(const Phase& phase);
  // Version 1 of every agent's codebook at its width (once per agent and width).
  void PublishCodebooks(std::span<const Codebook> codebooks);
  // The agents' tables of a learning phase (saic_qtable), their greedy policies and the exact
  // objective of the team.
  DecentralizedRun CollectTables(const PlannedPhase& planned, const Phase& phase,
                                 std::span<const Codebook> codebooks);
  // Publishes the exact objective of the policy of `planned` (saic_result).
  void PublishResult(const PlannedPhase& planned, double objective);
  // The DDS phase of a planned one (its index comes when it starts).
  Phase NewPhase(const PlannedPhase& planned) const;

  CoordinatorOptions options_;
  ExperimentParams params_;
  std::unique_ptr<Experiment> experiment_;
  int agents_;                      // K
  std::vector<std::string> peers_;  // every process but itself (PeerNames)
  Participant participant_;
  Topic<msg::PhaseControl> phase_topic_;
  Topic<msg::ObservationBatch> obs_topic_;
  Topic<msg::ActionBatch> action_topic_;
  Topic<msg::Codebook> codebook_topic_;
  Topic<msg::StepResultBatch> result_topic_;
  Topic<msg::PhaseSummary> summary_topic_;
  Topic<msg::QTable> qtable_topic_;
  Topic<msg::Result> evaluated_topic_;
  Writer<msg::PhaseControl> phases_;
  // saic_result: J and J / J* of every policy as it is evaluated (durable, one instance per
  // scheme and width, for late readers).
  Writer<msg::Result> evaluated_;
  // Its own status, like every process's: READY once the others are, RUNNING with the phase
  // under way (its own ticks in the centralized phase; the environment's episode in the
  // others), DONE or FAILED at the end.
  StatusReporter status_;
  DropLog drops_;       // what its readers refuse
  PinnedWriters pins_;  // whose writers its readers believe (saic/dds/pin.h)
  Roster roster_;       // which participant is which process
  WaitSet waitset_;     // the step results, while the agents run a phase
  Watchdog watchdog_;   // names a process that died
  std::vector<std::unique_ptr<Publisher>> publishers_;  // per agent partition
  std::vector<std::unique_ptr<Writer<msg::ActionBatch>>> actions_;
  std::vector<std::unique_ptr<Writer<msg::Codebook>>> codebooks_;
  std::unique_ptr<Subscriber> subscriber_;  // every agent partition
  std::unique_ptr<Inbox<msg::StepResultBatch>> results_;
  std::unique_ptr<Inbox<msg::PhaseSummary>> summaries_;
  std::unique_ptr<Inbox<msg::QTable>> qtables_;  // every agent partition
  std::uint32_t next_index_ = 0;
  std::set<std::pair<int, int>> published_;  // the (agent, B) whose codebooks are out
  CheckpointStore store_;  // its own: the run state, the centralized learner's checkpoints
  RunIdentity identity_;
  pb::RunState run_state_;
  bool must_hold_ = false;  // restarted: hold before the first unfinished phase
  int resumes_ = 0;
  std::chrono::steady_clock::time_point start_;
  double seconds_ = 0.0;  // until the result was written
};

}  // namespace saic::dds
