#include "channel_node.h"

#include <spdlog/spdlog.h>

#include "saic/dds/sequence.h"
#include "saic/files.h"

namespace saic::dds {

ChannelNode::ChannelNode(const ChannelOptions& options)
    : options_(options),
      params_(LoadConfig(options.config)),
      participant_(static_cast<dds_domainid_t>(options.domain)),
      phase_topic_(MakeTopic<msg::PhaseControl>(participant_)),
      code_topic_(MakeTopic<msg::CodeBatch>(participant_)),
      delivered_topic_(MakeTopic<msg::DeliveredBatch>(participant_)),
      status_(participant_, "channel", saic_msg_ROLE_CHANNEL, 0) {
  std::vector<std::string> all;
  for (int i = 1; i <= kNumAgents; ++i) {
    all.push_back(AgentPartition(i));
    publishers_.push_back(std::make_unique<Publisher>(participant_, std::vector{AgentPartition(i)}));
    delivered_.push_back(
        std::make_unique<Writer<msg::DeliveredBatch>>(*publishers_.back(), delivered_topic_));
  }
  code_subscriber_ = std::make_unique<Subscriber>(participant_, all);
  codes_ = std::make_unique<Inbox<msg::CodeBatch>>(participant_, *code_subscriber_, code_topic_);
  phases_ = std::make_unique<Inbox<msg::PhaseControl>>(participant_, participant_, phase_topic_);
}

void ChannelNode::Carry(const msg::CodeBatch& batch) {
  if (batch.agent_id < 1 || batch.agent_id > kNumAgents) return;
  if (!have_phase_ || batch.phase_index > phase_.index) {  // its phase control is on the way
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
  if (!channel_ || batch.run_id != phase_.run_id || batch.phase_index != phase_.index) return;
  CarryLanes(batch.run_id, batch.agent_id, batch.phase_index, batch.tick, View(batch.lanes));
}

void ChannelNode::CarryLanes(std::uint64_t run_id, std::uint16_t agent_id,
                             std::uint32_t phase_index, std::uint64_t tick,
                             std::span<const msg::CodeLane> lanes) {
  const int sender = agent_id - 1;
  const int receiver = 1 - sender;
  std::vector<msg::DeliveredLane> out;
  for (const auto& c : lanes) {
    if (c.lane >= phase_.lanes || c.bits > 16 || c.code >= (1u << c.bits)) continue;
    const Delivery d = channel_->Carry(sender, c.lane, c.code, c.bits);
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
  msg::DeliveredBatch b{};
  b.run_id = run_id;
  b.agent_id = static_cast<std::uint16_t>(receiver + 1);
  b.sender_id = agent_id;
  b.phase_index = phase_index;
  b.tick = tick;
  b.budget = static_cast<std::uint16_t>(channel_->model().params().budget);
  Borrow(b.lanes, out);
  delivered_[receiver]->Write(b);
}

int ChannelNode::Run() {
  const auto timeout = std::chrono::seconds(30);
  AwaitWriters(phases_->reader(), 1, timeout, "coordinator's phase control");
  AwaitWriters(codes_->reader(), kNumAgents, timeout, "agents' code writers");
  for (int i = 0; i < kNumAgents; ++i)
    AwaitReaders(*delivered_[i], 1, timeout, "agent " + std::to_string(i + 1) + " reading codes");
  status_.Report(saic_msg_STATE_READY);
  bool done = false;
  while (!done) {
    codes_->Drain([&](const msg::CodeBatch& b) { Carry(b); });
    phases_->Drain([&](const msg::PhaseControl& c) {
      if (have_phase_ && c.phase_index <= phase_.index) return;
      phase_ = FromWire(c);
      have_phase_ = true;
      if (phase_.kind == saic_msg_PHASE_DONE) {
        done = true;
        return;
      }
      // The lab's channel: B = C for coded phases, a perfect channel with full information.
      ChannelParams cp;
      cp.budget = phase_.kind == saic_msg_PHASE_FULL_INFORMATION ? 30 : std::max(phase_.bits, 0);
      if (phase_.kind == saic_msg_PHASE_DECENTRALIZED && phase_.bits == 0) cp.budget = 0;
      channel_ = std::make_unique<LaneChannel>(cp, Options(phase_, params_.cic_tail_fraction));
      spdlog::info("channel: phase {}, budget {} bits", phase_.index, cp.budget);
      // Codes that arrived before their phase control, in arrival order.
      std::vector<Stashed> later;
      for (Stashed& st : stash_) {
        if (st.phase_index == phase_.index && st.run_id == phase_.run_id)
          CarryLanes(st.run_id, st.agent_id, st.phase_index, st.tick, st.lanes);
        else if (st.phase_index > phase_.index)
          later.push_back(std::move(st));
      }
      stash_ = std::move(later);
    });
    if (done) break;
    // Wake on either inbox: wait briefly on the codes, then look at the phases again.
    try {
      bool any = false;
      codes_->Pump([&](const msg::CodeBatch& b) { Carry(b), any = true; }, [&] { return any; },
                   std::chrono::milliseconds(50), "codes");
    } catch (const Timeout&) {
    }
  }
  spdlog::info("channel: the coordinator says done");
  return 0;
}

}  // namespace saic::dds
