// saic-agent --id i: one agent as a DDS process. It holds its codebook and its Q-table
// (the core's AgentLearner); each step it encodes its cell, sends the code to the channel,
// reads every other agent's delivered code, applies the previous step's update, acts, and
// sends its action to the environment. At the end of a phase it writes its Q-table file.
#pragma once

#include <array>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "saic/dds/node.h"
#include "saic/dds/pin.h"
#include "saic/runner.h"

namespace saic::dds {

struct AgentOptions {
  int id = 1;  // 1-based
  int domain = 0;
  std::string config;
  int agents = 0;              // K, the agents of the team (0: the config's)
  std::string out;             // where the Q-table files go
  std::string checkpoint_dir;  // if set: checkpoints (when the phase asks for them) go here
  std::chrono::milliseconds timeout{30000};
};

class AgentNode {
 public:
  explicit AgentNode(const AgentOptions& options);
  ~AgentNode();
  int Run();

 private:
  // A phase the agent acts in (decentralized learning, or greedy execution with the policies
  // of every trained B). Its steps run in the listeners of the observations and the others'
  // codes, on Cyclone's receive thread, as the samples arrive; the main thread sets the phase
  // up, waits for its end (or a timeout), and reports.
  void RunActive(const Phase& phase);
  void OnObservations(const msg::ObservationBatch& b);
  void OnDelivered(const msg::DeliveredBatch& b);
  // The phase control listener: keeps the newest control after the one taken.
  void OnControl(const msg::PhaseControl& c);
  void Checkpoint(std::uint64_t step);    // the state at the start of the phase's step `step`
  void Resume(const Phase& phase);        // the state of the checkpoint of phase.first_tick
  void SaveRunState(const Phase& phase);  // the trained policies
  void LoadRunState(const Phase& phase);
  // As many steps as the samples at hand allow: observations of the tick -> codes out; the
  // others' codes back -> learn and act (or act greedily) -> actions out.
  void Advance();
  void SendCodes(const Codebook& codebook);
  // The others' deliveries of one tick, by sender (0-based; one's own slot stays empty).
  struct Deliveries {
    std::array<std::vector<msg::DeliveredLane>, kMaxAgents> lanes;
    std::array<bool, kMaxAgents> have{};
    int count = 0;
    // Every sender's budget (own included) they were delivered under, the smallest named
    // (DeliveredBatch.sender_budgets, or its budget for all).
    PerAgent budgets = UniformBudgets(kMaxBudget);
    void Add(int batch_budget, std::span<const std::uint16_t> sender_budgets);
  };
  static PerAgent UniformBudgets(int budget) {
    PerAgent b{};
    b.fill(budget);
    return b;
  }
  // Entry k of what agent i receives: the mixed-radix number of the senders' codes, in sender
  // order, sender j's read as one of per_sender[j] codes (DecentralizedTeam::Observe's layout).
  int Received(const Deliveries& d, std::size_t k, const PerAgent& per_sender) const;
  void FinishLearningStep(const Deliveries& others);
  void FinishGreedyStep(const Deliveries& others);
  void SendActions();
  void WriteQTable();                             // the file in --out and the sample on saic_qtable
  StepContext Context(std::uint64_t tick) const;  // what the active phase's samples must fit
  // A later phase's, before its control: the run's next phase, ticks 0 and 1.
  StepContext EarlyContext(std::uint64_t run_id, std::uint32_t phase_index) const;
  // Room for one more early sample: evicts the oldest candidate of a full key (reported as a
  // drop, and the new one is kept); refuses when all keys together are full.
  template <class Candidates>
  Verdict EarlyRoom(Candidates& candidates);
  void CountEarly();
  // The largest trained width combination that fits under every sender's budget
  // (ChooseCombination); with one budget C for all and every combination one B for all, the
  // largest trained B <= C.
  std::vector<int> CombinationUnder(const PerAgent& budgets) const;
  // The trained policy to act with on codes that came in `received` widths (one per sender, its
  // own slot the width it sent): the combination of those widths, else the largest under them.
  const std::vector<int>& CombinationOf(const PerAgent& received) const;
  // "2" or "2,1,2" (per sender), of the team's first agents_ entries.
  std::string WidthsText(std::span<const int> widths) const;
  Codebook AwaitCodebook(const Phase& phase);

  AgentOptions options_;
  ExperimentParams params_;
  std::unique_ptr<Experiment> experiment_;
  int agents_ = kNumAgents;  // K
  Participant participant_;
  Topic<msg::PhaseControl> phase_topic_;
  Topic<msg::ObservationBatch> obs_topic_;
  Topic<msg::CodeBatch> code_topic_;
  Topic<msg::DeliveredBatch> delivered_topic_;
  Topic<msg::ActionBatch> action_topic_;
  Topic<msg::Codebook> codebook_topic_;
  Topic<msg::QTable> qtable_topic_;
  StatusReporter status_;
  DropLog drops_;       // what its readers refuse
  PinnedWriters pins_;  // whose writers its readers believe (saic/dds/pin.h): before subscriber_
  Roster roster_;       // which participant is which process
  Publisher publisher_;
  Subscriber subscriber_;
  Writer<msg::CodeBatch> codes_;
  Writer<msg::ActionBatch> actions_;
  Writer<msg::QTable> qtables_;  // each learning phase's table, for the coordinator
  CheckpointStore store_;
  bool run_state_loaded_ = false;
  bool first_control_ = true;  // none taken yet by this process
  std::unique_ptr<Inbox<msg::Codebook>> codebooks_;
  std::unique_ptr<Inbox<msg::PhaseControl>> phases_;
  std::map<std::pair<Scheme, int>, std::pair<std::uint32_t, Codebook>>
      held_;  // (scheme, B) -> (version, codebook)

  // Everything below is shared with the listeners and guarded by mutex_.
  std::mutex mutex_;
  std::condition_variable changed_;  // the active phase ended or failed
  std::exception_ptr failure_;       // what a listener threw
  bool have_phase_ = false;
  std::optional<Phase> next_;        // a newer phase control: the phase under way stops for it
  std::uint32_t current_index_ = 0;  // the last phase control taken
  std::uint64_t current_run_ = 0;    // its run
  // The active phase.
  bool active_ = false;
  bool greedy_ = false;
  Phase phase_;
  Codebook own_;
  int received_ = 0;       // the code combinations it receives (R_i: per_sender_^(K - 1))
  PerAgent per_sender_{};  // the codes it can tell apart from each sender j, 2^min(B_j, C)
  std::unique_ptr<AgentLearner> learner_;
  PerAgent budgets_{};       // greedy execution: every sender's budget the last codes came under
  std::vector<int> in_use_;  // greedy execution: the combination encoding with now
  std::uint64_t tick_ = 0;
  bool codes_sent_ = false;    // for tick_
  bool expect_codes_ = false;  // tick_ has observations to act on: the others' codes come
  bool done_ = false;
  std::vector<msg::ObservationLane> lanes_;  // tick_'s observations
  std::map<std::uint64_t, std::vector<msg::ObservationLane>> obs_by_tick_;
  std::map<std::uint64_t, Deliveries> delivered_by_tick_;
  std::vector<msg::CodeLane> code_out_;
  std::vector<msg::ActionLane> action_out_;
  struct Policy {
    Codebook codebook;        // its own, at its width in the combination
    int received_codes = 0;   // R_i, the combinations of the others' codes
    std::vector<int> action;  // greedy, extracted once as the coordinator does
  };
  // By width combination (every sender's B_j), from the decentralized phases of this run.
  std::map<std::vector<int>, Policy> policies_;
  // Observations of a later phase that arrived before its phase control: (phase, tick).
  // (phase, tick, run): only ticks 0 and 1 of a phase can come before it is set up. Without
  // the phase's context a foreign sample cannot always be told from the genuine one, so up to
  // kEarlyCandidates of each key are kept and the first that fits the phase is taken.
  using EarlyKey = std::tuple<std::uint32_t, std::uint64_t, std::uint64_t>;
  static constexpr std::size_t kEarlyCandidates = 64;  // per key: then the oldest go
  static constexpr std::size_t kEarlyTotal = 1024;     // all keys together
  std::size_t early_count_ = 0;
  std::map<EarlyKey, std::deque<std::vector<msg::ObservationLane>>> early_;
  // The others' codes of such a phase: (phase, tick, run, sender) -> (budget, the budgets per
  // sender, deliveries).
  using EarlyDeliveryKey = std::tuple<std::uint32_t, std::uint64_t, std::uint64_t, std::uint16_t>;
  struct EarlyDelivery {
    int budget;
    std::vector<std::uint16_t> sender_budgets;
    std::vector<msg::DeliveredLane> lanes;
  };
  std::map<EarlyDeliveryKey, std::deque<EarlyDelivery>> early_delivered_;

  // Last: the listeners go first when the node is destroyed.
  std::unique_ptr<Inbox<msg::ObservationBatch>> observations_;
  std::unique_ptr<Inbox<msg::DeliveredBatch>> delivered_;
};

}  // namespace saic::dds
