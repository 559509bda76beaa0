#include "channel_node.h"

#include <spdlog/spdlog.h>

#include <utility>

#include "saic/dds/sequence.h"
#include "saic/files.h"

namespace saic::dds {

ChannelNode::ChannelNode(const ChannelOptions& options)
    : options_(options),
      params_(LoadRunConfig(options.config, options.agents)),
      agents_(params_.environment.agents),
      participant_(static_cast<dds_domainid_t>(options.domain)),
      phase_topic_(MakeTopic<msg::PhaseControl>(participant_)),
      code_topic_(MakeTopic<msg::CodeBatch>(participant_)),
      delivered_topic_(MakeTopic<msg::DeliveredBatch>(participant_)),
      settings_topic_(MakeTopic<msg::ChannelSettings>(participant_)),
      stats_topic_(MakeTopic<msg::ChannelStats>(participant_)),
      status_(participant_, Process(saic_msg_ROLE_CHANNEL)),
      drops_(Process(saic_msg_ROLE_CHANNEL).name, status_),
      pins_(participant_, drops_),
      roster_(participant_, pins_, Process(saic_msg_ROLE_CHANNEL).name, RunNames(agents_)),
      store_(options.checkpoint_dir, Process(saic_msg_ROLE_CHANNEL).name, /*background=*/true) {
  LogRemoved(store_.process(), store_.removed());
  // Channel settings are the operator's (saic-ctl, saic-web: not processes of the run), so
  // their topic is not guarded; only DDS Security's permissions say who may write them.
  settings_inbox_ =
      std::make_unique<Inbox<msg::ChannelSettings>>(participant_, participant_, settings_topic_);
  stats_ = std::make_unique<Writer<msg::ChannelStats>>(participant_, stats_topic_);
  std::vector<std::string> all;
  for (int i = 1; i <= agents_; ++i) {
    all.push_back(AgentPartition(i));
    publishers_.push_back(
        std::make_unique<Publisher>(participant_, std::vector{AgentPartition(i)}));
    delivered_.push_back(
        std::make_unique<Writer<msg::DeliveredBatch>>(*publishers_.back(), delivered_topic_));
  }
  code_subscriber_ = std::make_unique<Subscriber>(participant_, all);
  // Its other readers believe the run's processes only, from the start handshake on (Run).
  pins_.Guard(code_topic_, "codes");
  pins_.Guard(phase_topic_, "phase control");
}

ChannelNode::~ChannelNode() {
  codes_.reset();  // no code is carried any more: the listener goes first
}

void ChannelNode::Carry(const msg::CodeBatch& batch) {
  StepContext ctx;
  ctx.agents = agents_;
  ctx.cells = params_.environment.grid * params_.environment.grid;
  if (!have_phase_ || batch.phase_index > phase_.index) {  // its phase control is on the way
    ctx.lanes = msg::kMaxLanes;  // that phase's lanes and K are not known yet
    if (!drops_.Keep(ValidateCodeLanes(View(batch.lanes), ctx), "early codes")) return;
    Stashed st;
    st.run_id = batch.run_id;
    st.agent_id = batch.agent_id;
    st.phase_index = batch.phase_index;
    st.tick = batch.tick;
    auto v = View(batch.lanes);
    st.lanes.assign(v.begin(), v.end());
    stash_.push_back(std::move(st));
    return;
  }
  if (!channel_ || batch.phase_index < phase_.index) return;  // a phase that is over
  ctx.run_id = phase_.run_id;
  ctx.phase_index = phase_.index;
  ctx.lanes = phase_.lanes;
  ctx.episodes = phase_.episodes;
  // Every agent's codes of the tick under way, or of the next once the first is carried.
  ctx.ticks = TickWindow::From(carried_any_ ? last_tick_ : 0, 1);
  if (!drops_.Keep(ValidateCodes(batch, ctx), "codes")) return;
  CarryLanes(batch.run_id, batch.agent_id, batch.phase_index, batch.tick, View(batch.lanes));
}

void ChannelNode::CarryLanes(std::uint64_t run_id, std::uint16_t agent_id,
                             std::uint32_t phase_index, std::uint64_t tick,
                             std::span<const msg::CodeLane> lanes) {
  if (!carried_any_ || tick > last_tick_) {  // a step begins
    const std::uint64_t step = phase_.first_tick + tick;
    if (store_.enabled() && phase_.CheckpointDue(step)) {
      pb::Checkpoint c = CheckpointOf(phase_, step);
      ToProto(channel_->snapshot(), c.mutable_channel());
      // Reported once on disk (the store writes it in the background).
      store_.Write(Identity(phase_), std::move(c),
                   [this, index = phase_.index, purpose = phase_.purpose](std::uint64_t t) {
                     status_.SetCheckpoint(index, purpose, t);
                   });
    }
    // New settings take effect at a tick boundary: before the first code of a later tick.
    ApplyPendingSettings(tick);
  }
  carried_any_ = true;
  last_tick_ = tick;
  const int sender = agent_id - 1;
  std::vector<msg::DeliveredLane> out;
  for (int receiver = 0; receiver < agents_; ++receiver) {  // each link its own streams
    if (receiver == sender) continue;
    out.clear();
    for (const auto& c : lanes) {  // (lanes, widths and codes in range: ValidateCodeLanes)
      const Delivery d = channel_->Carry(sender, receiver, c.lane, c.code, c.bits);
      msg::DeliveredLane o{};
      o.episode = c.episode;
      o.step = c.step;
      o.lane = c.lane;
      o.code = static_cast<std::uint16_t>(d.code);
      o.bits = static_cast<std::uint8_t>(d.bits);
      o.erased = d.erased;
      o.truncated = d.bits < c.bits;
      o.final_observation = c.final_observation;
      out.push_back(o);
    }
    const ChannelParams& cp = channel_->model().params();
    msg::DeliveredBatch b{};
    b.run_id = run_id;
    b.agent_id = static_cast<std::uint16_t>(receiver + 1);
    b.sender_id = agent_id;
    b.phase_index = phase_index;
    b.tick = tick;
    b.budget = static_cast<std::uint16_t>(cp.budget_of(sender));
    b.settings_version = applied_version_;
    Borrow(b.lanes, out);
    // Every sender's budget, so that each agent knows its own and the others' (empty: all
    // `budget`, as before budgets per sender).
    wire_budgets_.assign(cp.sender_budgets.begin(), cp.sender_budgets.end());
    Borrow(b.sender_budgets, wire_budgets_);
    delivered_[receiver]->Write(b);
  }
  PublishStats(false);
}

ChannelParams ChannelNode::PhaseParams() const {
  // The lab's channel: B = C for coded phases, a perfect channel with full information;
  // saic-ctl's settings override the budget and the impairments of coded phases.
  ChannelParams cp;
  cp.budget = phase_.kind == saic_msg_PHASE_FULL_INFORMATION ? 30 : std::max(phase_.bits, 0);
  if (have_settings_ && phase_.kind != saic_msg_PHASE_FULL_INFORMATION) {
    cp.budget = settings_.budget;
    cp.erasure = settings_.erasure;
    cp.flip = settings_.flip;
    cp = WithSenderBudgets(cp, settings_senders_);
  }
  return cp;
}

void ChannelNode::ApplyPendingSettings(std::uint64_t tick) {
  if (!settings_pending_ || !channel_) return;
  settings_pending_ = false;
  have_settings_ = true;
  applied_version_ = settings_.version;
  applied_request_ = settings_.request_id;
  settings_tick_ = tick;
  channel_->model().set_params(PhaseParams());
  std::string per_sender;  // (only with budgets per sender: the line as before without them)
  for (std::size_t j = 0; j < settings_senders_.size(); ++j)
    per_sender.append(j == 0 ? " (per sender " : ",").append(std::to_string(settings_senders_[j]));
  if (!per_sender.empty()) per_sender += ")";
  spdlog::info(
      "channel: settings version {} (request {:x}) from tick {}: budget {} bits{}, erasure {}, "
      "flip {}",
      applied_version_, applied_request_, tick, settings_.budget, per_sender, settings_.erasure,
      settings_.flip);
  SaveRunState();
  PublishStats(true);
}

void ChannelNode::PublishStats(bool force) {
  if (!have_phase_) return;  // statistics belong to a run
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_publish_ < std::chrono::seconds(1)) return;
  const double dt = std::chrono::duration<double>(now - last_publish_).count();
  ChannelStats t = totals_;
  if (channel_) t += channel_->model().stats();
  msg::ChannelStats st{};
  st.run_id = phase_.run_id;
  st.phase_index = phase_.index;
  st.tick = last_tick_;
  st.settings_version = applied_version_;
  st.settings_tick = settings_tick_;
  st.settings_request_id = applied_request_;
  const ChannelParams cp = channel_ ? channel_->model().params() : ChannelParams{};
  st.budget = static_cast<std::uint16_t>(cp.budget);
  // One per sender, always: a watcher learns the team's size from it (saic-ctl --agent).
  wire_budgets_.clear();
  for (int j = 0; j < agents_; ++j)
    wire_budgets_.push_back(static_cast<std::uint16_t>(cp.budget_of(j)));
  Borrow(st.sender_budgets, wire_budgets_);
  st.erasure = cp.erasure;
  st.flip = cp.flip;
  st.messages = t.messages;
  st.bits = t.bits;
  st.truncated = t.truncated;
  st.erased = t.erased;
  st.flipped_bits = t.flipped_bits;
  if (last_publish_.time_since_epoch().count() > 0 && dt > 0) {
    st.messages_per_s = static_cast<double>(t.messages - last_stats_.messages) / dt;
    st.bits_per_s = static_cast<double>(t.bits - last_stats_.bits) / dt;
    st.truncated_per_s = static_cast<double>(t.truncated - last_stats_.truncated) / dt;
    st.erased_per_s = static_cast<double>(t.erased - last_stats_.erased) / dt;
    st.flipped_bits_per_s = static_cast<double>(t.flipped_bits - last_stats_.flipped_bits) / dt;
  }
  stats_->Write(st);
  status_.Progress(phase_, 0, last_tick_);
  last_stats_ = t;
  last_publish_ = now;
}

void ChannelNode::SaveRunState() {
  if (!store_.enabled() || !have_phase_) return;
  pb::RunState rs;
  rs.set_settings_version(applied_version_);
  rs.set_budget(settings_.budget);
  rs.set_erasure(settings_.erasure);
  rs.set_flip(settings_.flip);
  rs.set_settings_request_id(applied_request_);
  for (int c : settings_senders_) rs.add_sender_budgets(static_cast<unsigned>(c));
  store_.WriteRun(Identity(phase_), std::move(rs));
}

void ChannelNode::TakeControl(const Phase& next) {
  if (!run_state_loaded_ && store_.enabled()) {  // settings applied before a restart
    run_state_loaded_ = true;
    const auto rs = store_.ReadRun(Identity(next), [&](const pb::RunState& s) {
      CheckRunState(s, Rendezvous(params_.environment));
    });
    if (rs && rs->settings_version() > 0) {
      if (rs->settings_version() >
          std::max(applied_version_, settings_pending_ ? settings_.version : 0u)) {
        settings_.run_id = next.run_id;
        settings_.version = rs->settings_version();
        settings_.request_id = rs->settings_request_id();  // still the one in effect
        settings_.budget = static_cast<std::uint16_t>(rs->budget());
        settings_.erasure = rs->erasure();
        settings_.flip = rs->flip();
        settings_senders_.assign(rs->sender_budgets().begin(), rs->sender_budgets().end());
        settings_pending_ = true;
        spdlog::info("channel: settings version {} (request {:x}) from before the restart",
                     settings_.version, settings_.request_id);
      }
    }
  }
  phase_ = next;
  have_phase_ = true;
  store_.Drain();  // no checkpoint of the phase before is reported for this control
  status_.SetCheckpoint(next.index, next.purpose, store_.Latest(next.purpose));
  // The run's totals go on with a finished phase's counts (a phase stopped and resumed counts
  // from its checkpoint again).
  if (channel_ && next.purpose != model_purpose_) totals_ += channel_->model().stats();
  channel_.reset();
  carried_any_ = false;
  if (next.hold()) {
    spdlog::info("channel: hold (control {})", next.index);
    hold_due_ = true;  // reported by Run, without the lock (Roster::AwaitLive)
    stash_.clear();
    return;
  }
  const ChannelParams cp = PhaseParams();
  channel_ = std::make_unique<LaneChannel>(cp, Options(phase_, params_), agents_);
  model_purpose_ = phase_.purpose;
  // (the centralized phase's codes do not pass the channel: nothing of it to resume)
  if (phase_.first_tick > 0 && phase_.kind != saic_msg_PHASE_CENTRALIZED) {
    store_.Resume(Identity(phase_), phase_.purpose, phase_.first_tick, phase_.lanes,
                  phase_.episodes, [&](const pb::Checkpoint& c) {
                    if (!c.has_channel()) throw InputError("not a channel checkpoint");
                    channel_->Restore(FromProto(c.channel()));
                  });
    spdlog::info("channel: phase {} resumed at tick {}", phase_.index, phase_.first_tick);
  }
  if (settings_pending_) ApplyPendingSettings(0);
  spdlog::info("channel: phase {}, budget {} bits", phase_.index, cp.budget);
  // Codes that arrived before their phase control, in arrival order, now checked whole against
  // the phase (its lanes and K, the sender, the first step: no later one can come before the
  // channel carried it).
  StepContext ctx;
  ctx.agents = agents_;
  ctx.cells = params_.environment.grid * params_.environment.grid;
  ctx.run_id = phase_.run_id;
  ctx.phase_index = phase_.index;
  ctx.lanes = phase_.lanes;
  ctx.episodes = phase_.episodes;
  ctx.ticks = TickWindow::From(0, 1);
  std::vector<Stashed> later;
  for (Stashed& st : stash_) {
    if (st.phase_index == phase_.index && st.run_id == phase_.run_id) {
      msg::CodeBatch b{};
      b.run_id = st.run_id;
      b.agent_id = st.agent_id;
      b.phase_index = st.phase_index;
      b.tick = st.tick;
      Borrow(b.lanes, st.lanes);
      if (drops_.Keep(ValidateCodes(b, ctx), "early codes"))
        CarryLanes(st.run_id, st.agent_id, st.phase_index, st.tick, st.lanes);
    } else if (st.phase_index > phase_.index) {
      later.push_back(std::move(st));
    }
  }
  stash_ = std::move(later);
}

int ChannelNode::Run() {
  const auto timeout = options_.timeout;
  status_.Report(saic_msg_STATE_STARTING, "start handshake");
  if (!roster_.Handshake(timeout)) return 0;  // restarted after the run's end
  codes_ = std::make_unique<Inbox<msg::CodeBatch>>(participant_, *code_subscriber_, code_topic_);
  phases_ = std::make_unique<Inbox<msg::PhaseControl>>(participant_, participant_, phase_topic_);
  AwaitWriters(phases_->reader(), 1, timeout, "coordinator's phase control");
  AwaitWriters(codes_->reader(), static_cast<std::uint32_t>(agents_), timeout,
               "agents' code writers");
  for (int i = 0; i < agents_; ++i)
    AwaitReaders(*delivered_[i], 1, timeout, "agent " + std::to_string(i + 1) + " reading codes");
  codes_->Listen(mutex_, [this](const msg::CodeBatch& b) { Carry(b); });
  WaitSet waitset(participant_);
  waitset.Attach(phases_->reader().condition(), 1);
  waitset.Attach(settings_inbox_->reader().condition(), 2);
  status_.Report(saic_msg_STATE_READY);
  bool done = false;
  while (!done) {
    std::unique_lock lock(mutex_);
    if (auto failure = codes_->failure()) std::rethrow_exception(failure);
    settings_inbox_->Drain([&](const msg::ChannelSettings& c) {
      ChannelSettingsContext ctx;  // newer than applied or pending, for this run (or any)
      ctx.run_id = have_phase_ ? phase_.run_id : 0;
      ctx.version = std::max(applied_version_, settings_pending_ ? settings_.version : 0u);
      ctx.agents = agents_;
      if (!drops_.Keep(ValidateChannelSettings(c, ctx), "channel settings")) return;
      settings_ = c;
      const auto senders = View(c.sender_budgets);  // (the sample's: copied, not kept)
      settings_senders_.assign(senders.begin(), senders.end());
      settings_.sender_budgets = {};
      settings_pending_ = true;
    });
    phases_->Drain([&](const msg::PhaseControl& c) {
      PhaseControlContext ctx;
      ctx.have_phase = have_phase_;
      ctx.last_phase = phase_.index;
      ctx.agents = agents_;
      if (!drops_.Keep(ValidatePhaseControl(c, ctx), "phase control")) return;
      const Phase next = FromWire(c);
      if (next.kind == saic_msg_PHASE_DONE) {
        phase_ = next;
        have_phase_ = true;
        done = true;
        return;
      }
      if (SkipsResumeAfterRestart(first_control_, next, "channel")) {
        phase_ = next;  // known, not run
        phase_.kind = saic_msg_PHASE_NONE;
        have_phase_ = true;
        return;
      }
      TakeControl(next);
    });
    if (done) break;
    PublishStats(false);  // about once a second, whatever the phase
    status_.Refresh();    // (a hold, between phases: still there)
    const bool hold = std::exchange(hold_due_, false);
    lock.unlock();
    if (hold) {
      roster_.AwaitLive(StepTimeout(phase_, timeout));
      status_.Report(saic_msg_STATE_READY, "holding");
    }
    for (dds_attach_t t : waitset.Wait(DDS_MSECS(200)))
      if (t == WaitSet::kShutdown) throw Interrupted("interrupted");
  }
  spdlog::info("channel: the coordinator says done; DDS {}",
               Describe(SumWriterStatistics(participant_)));
  return 0;
}

}  // namespace saic::dds
