// saic-environment: runs the rendezvous task for L lanes over DDS. It drives the core's own
// lockstep loop (runner.h RunPhase) with a team whose calls become samples: each step it
// publishes every agent's ObservationBatch (with the previous transition's outcome) and waits
// for every agent's ActionBatch; in the centralized phase the coordinator answers for all of them.
#pragma once

#include <array>
#include <condition_variable>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "saic/dds/node.h"
#include "saic/dds/pin.h"

namespace saic::dds {

struct EnvironmentOptions {
  int domain = 0;
  std::string config;
  int agents = 0;  // K, the agents of the team (0: the config's)
  std::chrono::milliseconds timeout{30000};
  std::string
      out;  // if set: greedy_execution_returns.csv of every greedy-execution phase goes here
  std::string checkpoint_dir;  // if set: checkpoints (when the phase asks for them) go here
  // A progress line in the log this often during a phase (zero: none): the tick, the episodes
  // finished and the rate over exactly that window (bench/soak.sh reads it).
  std::chrono::milliseconds progress{10000};
};

class EnvironmentNode {
 public:
  explicit EnvironmentNode(const EnvironmentOptions& options);
  // Runs phases until the coordinator says done; returns the exit code.
  int Run();

 private:
  class WireTeam;
  class ProgressReporter;
  void RunOnePhase(const Phase& phase);
  // Waits for the coordinator's observations reader of the centralized `phase` in agent
  // partition `agent` (0-based; CentralObservationsTag); throws Superseded when a newer
  // control comes meanwhile, Timeout after options_.timeout.
  void AwaitCoordinatorReader(int agent, const Phase& phase, const std::string& whose);
  // The actions listener (Cyclone's receive thread, mutex_ held): collects each tick's actions
  // of every agent and wakes the stepping thread once all are there.
  void OnActions(const msg::ActionBatch& a);
  // The phase control listener (mutex_ held): keeps the newest control after the one taken.
  void OnControl(const msg::PhaseControl& c);

  EnvironmentOptions options_;
  ExperimentParams params_;
  std::unique_ptr<Experiment> experiment_;
  Participant participant_;
  Topic<msg::PhaseControl> phase_topic_;
  Topic<msg::ObservationBatch> obs_topic_;
  Topic<msg::ActionBatch> action_topic_;
  Topic<msg::StepResultBatch> result_topic_;
  Topic<msg::PhaseSummary> summary_topic_;
  std::vector<std::unique_ptr<Publisher>> publishers_;  // one per agent partition
  std::vector<std::unique_ptr<Writer<msg::ObservationBatch>>> obs_writers_;
  std::unique_ptr<Subscriber> action_subscriber_;  // all agent partitions
  std::unique_ptr<Inbox<msg::PhaseControl>> phases_;
  Writer<msg::StepResultBatch> results_;
  Writer<msg::PhaseSummary> summaries_;
  Topic<msg::Progress> progress_topic_;
  Writer<msg::Progress> progress_;  // saic_progress (Monitor: never slows the run)
  StatusReporter status_;
  DropLog drops_;       // what its readers refuse
  PinnedWriters pins_;  // whose writers its readers believe (saic/dds/pin.h)
  Roster roster_;       // which participant is which process
  CheckpointStore store_;
  bool first_control_ = true;  // none taken yet by this process

  // Shared with the actions listener, under mutex_.
  struct Pending {
    std::array<std::vector<msg::ActionLane>, kMaxAgents> lanes;
    std::array<bool, kMaxAgents> have{};
    int count = 0;
  };
  int agents_ = kNumAgents;  // K, the team's size (the config's, or --agents)
  std::mutex mutex_;
  std::condition_variable actions_changed_;
  std::exception_ptr action_failure_;
  bool active_ = false;
  std::uint64_t phase_run_ = 0;
  std::uint32_t phase_index_ = 0;
  int phase_lanes_ = 1;
  std::int64_t phase_episodes_ = 0;
  std::uint64_t tick_ = 0;  // the tick whose actions are awaited
  std::map<std::uint64_t, Pending> actions_by_tick_;
  std::uint32_t last_phase_ = 0;  // the last phase control taken
  bool have_phase_ = false;
  std::optional<Phase> next_;  // a newer control: the phase under way stops for it
  // Last: their listeners stop before the state above goes.
  std::unique_ptr<Inbox<msg::ActionBatch>> actions_;
};

}  // namespace saic::dds
