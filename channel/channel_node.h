// saic-channel: the rate-limited channel as a DDS process. Each step it takes agent i's
// CodeBatch, carries every code through the core's channel model to every other agent (budget
// C keeps the most significant bits; seeded erasure and flips, a stream per lane and link,
// sender to receiver) and publishes one DeliveredBatch per receiver. saic-ctl may give each
// sender a budget of its own (ChannelSettings.sender_budgets): its codes are carried under it.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "saic/dds/node.h"
#include "saic/dds/pin.h"
#include "saic/runner.h"

namespace saic::dds {

struct ChannelOptions {
  int domain = 0;
  std::string config;
  int agents = 0;              // K, the agents of the team (0: the config's)
  std::string checkpoint_dir;  // if set: checkpoints (when the phase asks for them) go here
  std::chrono::milliseconds timeout{30000};  // the wait for its peers' endpoints at start
};

class ChannelNode {
 public:
  explicit ChannelNode(const ChannelOptions& options);
  ~ChannelNode();
  int Run();

 private:
  void Carry(const msg::CodeBatch& batch);
  void CarryLanes(std::uint64_t run_id, std::uint16_t agent_id, std::uint32_t phase_index,
                  std::uint64_t tick, std::span<const msg::CodeLane> lanes);
  struct Stashed {
    std::uint64_t run_id;
    std::uint16_t agent_id;
    std::uint32_t phase_index;
    std::uint64_t tick;
    std::vector<msg::CodeLane> lanes;
  };

  ChannelOptions options_;
  ExperimentParams params_;
  int agents_ = kNumAgents;  // K
  // Codes are carried on Cyclone's receive thread as they arrive (Inbox::Listen); the main
  // thread handles phases, settings and statistics. Everything below is under this mutex.
  std::mutex mutex_;
  Participant participant_;
  Topic<msg::PhaseControl> phase_topic_;
  Topic<msg::CodeBatch> code_topic_;
  Topic<msg::DeliveredBatch> delivered_topic_;
  Topic<msg::ChannelSettings> settings_topic_;
  Topic<msg::ChannelStats> stats_topic_;
  StatusReporter status_;
  DropLog drops_;       // what its readers refuse
  PinnedWriters pins_;  // whose writers its readers believe (saic/dds/pin.h)
  Roster roster_;       // which participant is which process
  std::unique_ptr<Subscriber> code_subscriber_;
  std::unique_ptr<Inbox<msg::CodeBatch>> codes_;
  std::unique_ptr<Inbox<msg::PhaseControl>> phases_;
  std::vector<std::unique_ptr<Publisher>> publishers_;
  std::vector<std::unique_ptr<Writer<msg::DeliveredBatch>>> delivered_;
  bool have_phase_ = false;
  Phase phase_;
  std::unique_ptr<LaneChannel> channel_;
  std::vector<Stashed> stash_;  // codes of a phase whose control has not arrived yet
  void ApplyPendingSettings(std::uint64_t tick);
  ChannelParams PhaseParams() const;
  void PublishStats(bool force);
  void TakeControl(const Phase& next);  // a new phase, a resumed one, or a hold
  void SaveRunState();                  // the settings applied (they outlive a restart)
  CheckpointStore store_;
  bool run_state_loaded_ = false;
  bool first_control_ = true;        // none taken yet by this process
  bool hold_due_ = false;            // a hold taken, its status not yet reported
  std::uint64_t model_purpose_ = 0;  // the phase channel_ carries
  std::unique_ptr<Inbox<msg::ChannelSettings>> settings_inbox_;
  std::unique_ptr<Writer<msg::ChannelStats>> stats_;
  bool have_settings_ = false;  // saic-ctl set something: it overrides the phase's budget
  bool settings_pending_ = false;
  // The latest received (pending or applied); its sender_budgets (a view into a sample) are
  // copied into settings_senders_ (empty: the budget for every sender).
  msg::ChannelSettings settings_{};
  std::vector<int> settings_senders_;
  std::vector<std::uint16_t> wire_budgets_;  // the budgets per sender of the samples written
  std::uint32_t applied_version_ = 0;
  std::uint64_t applied_request_ = 0;  // the setter's request id of the applied settings
  std::uint64_t settings_tick_ = 0;    // the step at which the applied settings took effect
  std::uint64_t last_tick_ = 0;
  bool carried_any_ = false;
  ChannelStats totals_;  // over the whole run (the per-phase models' stats added up)
  ChannelStats last_stats_;
  std::chrono::steady_clock::time_point last_publish_{};
};

}  // namespace saic::dds
