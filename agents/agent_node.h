// saic-agent --id i: one agent as a DDS process. It holds its codebook and its Q-table
// (the core's AgentLearner); each step it encodes its cell, sends the code to the channel,
// reads the partner's delivered code, applies the previous step's update, acts, and sends its
// action to the environment. At the end of a phase it writes its Q-table file.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "saic/dds/node.h"
#include "saic/runner.h"

namespace saic::dds {

struct AgentOptions {
  int id = 1;  // 1-based
  int domain = 0;
  std::string config;
  std::string out;  // where the Q-table files go
  std::chrono::milliseconds timeout{30000};
};

class AgentNode {
 public:
  explicit AgentNode(const AgentOptions& options);
  int Run();

 private:
  void RunDecentralized(const Phase& phase);
  // Greedy execution with the policies of every trained B: encode with the largest trained
  // B <= the budget last delivered, act with the policy of the width the partner's code came in.
  void RunEvaluation(const Phase& phase);
  void SkipPhase(const Phase& phase);
  Codebook AwaitCodebook(const Phase& phase);
  // One step's traffic, the same in every phase the agent acts in: the observations of a tick
  // (checked), the codes out and the partner's codes back (checked against the observations;
  // `budget` gets the budget they were carried under), the actions out (action_out_).
  std::vector<msg::ObservationLane> TakeObservations(const Phase& phase, std::uint64_t tick);
  std::vector<msg::DeliveredLane> ExchangeCodes(const Phase& phase, std::uint64_t tick,
                                                const std::vector<msg::ObservationLane>& lanes,
                                                const Codebook& codebook, int* budget);
  void SendActions(const Phase& phase, std::uint64_t tick);
  bool NewerPhase(Phase* next);

  AgentOptions options_;
  ExperimentParams params_;
  std::unique_ptr<Experiment> experiment_;
  Participant participant_;
  Topic<msg::PhaseControl> phase_topic_;
  Topic<msg::ObservationBatch> obs_topic_;
  Topic<msg::CodeBatch> code_topic_;
  Topic<msg::DeliveredBatch> delivered_topic_;
  Topic<msg::ActionBatch> action_topic_;
  Topic<msg::Codebook> codebook_topic_;
  Publisher publisher_;
  Subscriber subscriber_;
  Writer<msg::CodeBatch> codes_;
  Writer<msg::ActionBatch> actions_;
  StatusReporter status_;
  std::unique_ptr<Inbox<msg::ObservationBatch>> observations_;
  std::unique_ptr<Inbox<msg::DeliveredBatch>> delivered_;
  std::unique_ptr<Inbox<msg::Codebook>> codebooks_;
  std::unique_ptr<Inbox<msg::PhaseControl>> phases_;
  bool have_phase_ = false;
  std::uint32_t last_phase_ = 0;
  std::vector<Phase> queued_;
  struct Policy {
    Codebook codebook;
    int received_codes = 0;
    std::vector<int> action;  // greedy, extracted once as the coordinator does
  };
  std::map<int, Policy> policies_;  // by B, from the decentralized phases of this run
  std::map<std::uint64_t, std::vector<msg::ObservationLane>> obs_by_tick_;  // this phase's
  std::vector<msg::CodeLane> code_out_;
  std::vector<msg::ActionLane> action_out_;
  // Observations of a later phase that arrived while the centralized phase ran: (phase, tick).
  std::map<std::pair<std::uint32_t, std::uint64_t>, std::vector<msg::ObservationLane>> early_;
};

}  // namespace saic::dds
