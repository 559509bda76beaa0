#include "agent_node.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>

#include "saic/dds/sequence.h"
#include "saic/files.h"

namespace saic::dds {

AgentNode::AgentNode(const AgentOptions& options)
    : options_(options),
      params_(LoadConfig(options.config)),
      experiment_(std::make_unique<Experiment>(params_)),
      participant_(static_cast<dds_domainid_t>(options.domain)),
      phase_topic_(MakeTopic<msg::PhaseControl>(participant_)),
      obs_topic_(MakeTopic<msg::ObservationBatch>(participant_)),
      code_topic_(MakeTopic<msg::CodeBatch>(participant_)),
      delivered_topic_(MakeTopic<msg::DeliveredBatch>(participant_)),
      action_topic_(MakeTopic<msg::ActionBatch>(participant_)),
      codebook_topic_(MakeTopic<msg::Codebook>(participant_)),
      publisher_(participant_, std::vector{AgentPartition(options.id)}),
      subscriber_(participant_, std::vector{AgentPartition(options.id)}),
      codes_(publisher_, code_topic_),
      actions_(publisher_, action_topic_),
      status_(participant_, "agent" + std::to_string(options.id), saic_msg_ROLE_AGENT, options.id) {
  observations_ = std::make_unique<Inbox<msg::ObservationBatch>>(participant_, subscriber_, obs_topic_);
  delivered_ = std::make_unique<Inbox<msg::DeliveredBatch>>(participant_, subscriber_, delivered_topic_);
  codebooks_ = std::make_unique<Inbox<msg::Codebook>>(participant_, subscriber_, codebook_topic_);
  phases_ = std::make_unique<Inbox<msg::PhaseControl>>(participant_, participant_, phase_topic_);
}

bool AgentNode::NewerPhase(Phase* next) {
  bool got = false;
  phases_->Drain([&](const msg::PhaseControl& c) {
    if (have_phase_ && c.phase_index <= last_phase_) return;
    *next = FromWire(c);
    got = true;
  });
  return got;
}

int AgentNode::Run() {
  const auto& t = options_.timeout;
  AwaitWriters(phases_->reader(), 1, t, "coordinator's phase control");
  AwaitWriters(codebooks_->reader(), 1, t, "coordinator's codebooks");
  AwaitWriters(observations_->reader(), 1, t, "environment's observations");
  AwaitWriters(delivered_->reader(), 1, t, "channel's deliveries");
  AwaitReaders(codes_, 1, t, "channel reading codes");
  AwaitReaders(actions_, 1, t, "environment reading actions");
  status_.Report(saic_msg_STATE_READY);
  while (true) {
    Phase next;
    if (!queued_.empty()) {
      next = queued_.front();
      queued_.erase(queued_.begin());
    } else {
      bool got = false;
      // Keep the environment unblocked while waiting: observations of a later phase are kept.
      while (!got) {
        observations_->Drain([&](const msg::ObservationBatch& b) {
          if (have_phase_ && b.phase_index <= last_phase_) return;
          auto v = View(b.lanes);
          early_[{b.phase_index, b.tick}].assign(v.begin(), v.end());
        });
        try {
          phases_->Pump([&](const msg::PhaseControl& c) {
                          if (got || (have_phase_ && c.phase_index <= last_phase_)) return;
                          next = FromWire(c);
                          got = true;
                        },
                        [&] { return got; }, std::chrono::milliseconds(50), "phase control");
        } catch (const Timeout&) {
        }
      }
    }
    have_phase_ = true;
    last_phase_ = next.index;
    if (next.kind == saic_msg_PHASE_DONE) {
      spdlog::info("agent {}: the coordinator says done", options_.id);
      return 0;
    }
    if (next.kind == saic_msg_PHASE_CENTRALIZED) SkipPhase(next);
    else if (next.kind == saic_msg_PHASE_EVALUATION) RunEvaluation(next);
    else RunDecentralized(next);
  }
}

// The centralized phase: the coordinator acts for both agents. Observations of this phase are
// dropped, those of a later phase kept, until the next phase control arrives.
void AgentNode::SkipPhase(const Phase& phase) {
  spdlog::info("agent {}: phase {} is centralized; waiting", options_.id, phase.index);
  auto keep_later = [&](const msg::ObservationBatch& b) {
    if (b.phase_index <= phase.index) return;
    auto v = View(b.lanes);
    early_[{b.phase_index, b.tick}].assign(v.begin(), v.end());
  };
  while (true) {
    observations_->Drain(keep_later);
    Phase next;
    if (NewerPhase(&next)) {
      queued_.push_back(next);
      return;
    }
    try {
      bool any = false;
      observations_->Pump([&](const msg::ObservationBatch& b) { keep_later(b), any = true; },
                          [&] { return any; }, std::chrono::milliseconds(50), "observations");
    } catch (const Timeout&) {
    }
  }
}

Codebook AgentNode::AwaitCodebook(const Phase& phase) {
  const Rendezvous& env = experiment_->env();
  if (phase.kind == saic_msg_PHASE_FULL_INFORMATION) return FullInformationCodebook(env);
  if (phase.scheme == Scheme::kNoComm) return NoCommunicationCodebook(env);
  Codebook cb;
  std::uint32_t version = 0;
  codebooks_->Pump(
      [&](const msg::Codebook& m) {
        if (m.run_id != phase.run_id || m.agent_id != options_.id ||
            FromWire(m.scheme) != phase.scheme || m.bits != phase.bits || m.version <= version)
          return;
        Codebook c;
        c.bits = m.bits;
        for (auto code : View(m.codes)) c.code.push_back(code);
        if (m.grid != env.grid() || m.goal != env.goal() + 1) return;
        try {
          Validate(c, env);
        } catch (const InputError& e) {
          spdlog::warn("agent {}: dropped a bad codebook: {}", options_.id, e.what());
          return;
        }
        cb = c;
        version = m.version;
      },
      [&] { return version > 0; }, options_.timeout, "codebook");
  return cb;
}

std::vector<msg::ObservationLane> AgentNode::TakeObservations(const Phase& phase,
                                                              std::uint64_t tick) {
  observations_->Pump(
      [&](const msg::ObservationBatch& b) {
        if (b.run_id != phase.run_id || b.phase_index != phase.index || b.tick < tick) return;
        auto v = View(b.lanes);
        obs_by_tick_[b.tick].assign(v.begin(), v.end());
      },
      [&] { return obs_by_tick_.count(tick) > 0; }, options_.timeout,
      "observations of tick " + std::to_string(tick));
  std::vector<msg::ObservationLane> lanes = std::move(obs_by_tick_[tick]);
  obs_by_tick_.erase(tick);
  const int cells = experiment_->env().num_cells();
  for (const auto& o : lanes)
    if (!o.idle && (o.lane >= phase.lanes || o.cell < 1 || o.cell > cells))
      throw InputError("observation of lane " + std::to_string(o.lane) + " out of range");
  return lanes;
}

std::vector<msg::DeliveredLane> AgentNode::ExchangeCodes(
    const Phase& phase, std::uint64_t tick, const std::vector<msg::ObservationLane>& lanes,
    const Codebook& codebook, int* budget) {
  code_out_.clear();
  for (const auto& o : lanes) {  // every observation's code, in lane order
    if (o.idle) continue;
    msg::CodeLane c{};
    c.episode = o.episode;
    c.step = o.step;
    c.lane = o.lane;
    c.code = static_cast<std::uint16_t>(codebook.Encode(o.cell - 1));
    c.bits = static_cast<std::uint8_t>(codebook.bits);
    c.final_observation = o.final_observation;
    code_out_.push_back(c);
  }
  if (code_out_.empty()) return {};
  msg::CodeBatch cb{};
  cb.run_id = phase.run_id;
  cb.agent_id = static_cast<std::uint16_t>(options_.id);
  cb.phase_index = phase.index;
  cb.tick = tick;
  Borrow(cb.lanes, code_out_);
  codes_.Write(cb);
  std::map<std::uint64_t, std::pair<int, std::vector<msg::DeliveredLane>>> got;
  delivered_->Pump(
      [&](const msg::DeliveredBatch& b) {
        if (b.run_id != phase.run_id || b.phase_index != phase.index || b.tick != tick ||
            b.agent_id != options_.id)
          return;
        auto v = View(b.lanes);
        got[b.tick] = {b.budget, {v.begin(), v.end()}};
      },
      [&] { return got.count(tick) > 0; }, options_.timeout,
      "partner's codes of tick " + std::to_string(tick));
  auto& [delivered_budget, partner] = got[tick];
  if (budget) *budget = delivered_budget;
  // The partner's codes come in the order of the observations: one per non-idle entry.
  std::size_t k = 0;
  for (const auto& o : lanes) {
    if (o.idle) continue;
    if (k >= partner.size() || partner[k].lane != o.lane)
      throw InputError("the partner's codes do not match the observations of tick " +
                       std::to_string(tick));
    ++k;
  }
  return std::move(partner);
}

void AgentNode::SendActions(const Phase& phase, std::uint64_t tick) {
  msg::ActionBatch ab{};
  ab.run_id = phase.run_id;
  ab.agent_id = static_cast<std::uint16_t>(options_.id);
  ab.phase_index = phase.index;
  ab.tick = tick;
  Borrow(ab.lanes, action_out_);
  actions_.Write(ab);
}

void AgentNode::RunDecentralized(const Phase& phase) {
  const Rendezvous& env = experiment_->env();
  const ExperimentParams& p = experiment_->params();
  const int i = options_.id - 1;
  const Codebook own = AwaitCodebook(phase);
  // The partner's code width is the same B (the scheme's); the channel carries min(B, C).
  const int budget = phase.kind == saic_msg_PHASE_FULL_INFORMATION ? 30 : phase.bits;
  const int received = ReceivedCodes(own, budget);
  AgentLearner learner(i, own, received, env.num_cells(), PhaseLearner(p, phase.kind),
                       Options(phase, p.cic_tail_fraction));
  AwaitReaders(codes_, 1, options_.timeout, "channel reading agent " + std::to_string(options_.id));
  AwaitReaders(actions_, 1, options_.timeout, "environment reading agent " + std::to_string(options_.id));
  spdlog::info("agent {}: phase {} ({} B = {})", options_.id, phase.index, SchemeName(phase.scheme),
               own.bits);
  obs_by_tick_.clear();
  for (auto it = early_.begin(); it != early_.end();) {  // kept while the last phase ran
    if (it->first.first == phase.index) obs_by_tick_[it->first.second] = std::move(it->second);
    it = it->first.first <= phase.index ? early_.erase(it) : std::next(it);
  }
  std::uint64_t tick = 0;
  while (true) {
    const std::vector<msg::ObservationLane> lanes = TakeObservations(phase, tick);
    // 1. send every observation's code, receive the partner's
    const std::vector<msg::DeliveredLane> partner = ExchangeCodes(phase, tick, lanes, own, nullptr);
    // 2. observe: own cell and the partner's code, entry by entry (the same order both ways)
    std::size_t k = 0;
    for (const auto& o : lanes) {
      if (o.idle) continue;
      const int code = std::min<int>(partner[k++].code, received - 1);
      learner.Observe(o.lane, o.cell - 1, code, o.final_observation ? kFinal : kCurrent);
    }
    // 3. the pending updates, in lane order
    for (const auto& o : lanes)
      if (o.pending)
        learner.Learn(o.lane, o.reward, o.terminated || o.stuck, o.stuck,
                      o.truncated ? kFinal : kCurrent);
    // 4. act
    action_out_.clear();
    for (const auto& o : lanes) {
      if (o.idle || o.final_observation) continue;
      msg::ActionLane a{};
      a.episode = o.episode;
      a.step = o.step;
      a.lane = o.lane;
      a.action = static_cast<std::uint8_t>(learner.Act(o.lane, o.episode));
      action_out_.push_back(a);
    }
    const bool last = action_out_.empty();
    if (last && phase.kind == saic_msg_PHASE_DECENTRALIZED) {  // keep the greedy policy of this B
      Policy pol;
      pol.codebook = own;
      pol.received_codes = received;
      Rng extract = Rng::Stream(phase.seed, phase.purpose, kRoleExtract + static_cast<std::uint64_t>(i), 0);
      pol.action = learner.learner().GreedyPolicy(extract);
      policies_[own.bits] = std::move(pol);
    }
    if (last) {  // nothing to act on: the phase is over; keep the table before saying so
      std::filesystem::create_directories(options_.out);
      const auto& q = learner.learner();
      WriteMessage((std::filesystem::path(options_.out) / ("qtable_agent" + std::to_string(options_.id))).string(),
                   QTableProto(SchemeName(phase.kind == saic_msg_PHASE_FULL_INFORMATION
                                              ? Scheme::kFullInformation
                                              : phase.scheme),
                               {static_cast<unsigned>(options_.id)}, q.num_states(), kNumActions,
                               "own_code", received, q.q_values(), q.visit_counts(), env));
    }
    SendActions(phase, tick);
    ++tick;
    if (!lanes.empty()) status_.Progress(phase, lanes.back().episode, tick);
    if (last) break;
  }
  spdlog::info("agent {}: phase {} done after {} ticks", options_.id, phase.index, tick);
}

void AgentNode::RunEvaluation(const Phase& phase) {
  if (policies_.empty()) throw InputError("evaluation phase without a trained policy");
  auto largest_at_most = [&](int bits) {  // the largest trained B <= bits (else the smallest)
    auto it = policies_.upper_bound(bits);
    return it == policies_.begin() ? it->first : std::prev(it)->first;
  };
  int budget = phase.bits;
  int in_use = largest_at_most(budget);
  spdlog::info("agent {}: phase {} (evaluation, trained B:{}), B = {} from tick 0", options_.id,
               phase.index, [&] {
                 std::string s;
                 for (const auto& [b, p] : policies_) s.append(" ").append(std::to_string(b));
                 return s;
               }(),
               in_use);
  obs_by_tick_.clear();
  for (std::uint64_t tick = 0;; ++tick) {
    const std::vector<msg::ObservationLane> lanes = TakeObservations(phase, tick);
    // Switch within one step: the width for this step follows the budget last delivered.
    const int want = largest_at_most(budget);
    if (want != in_use) {
      spdlog::info("agent {}: B = {} from tick {} (budget {})", options_.id, want, tick, budget);
      in_use = want;
    }
    const std::vector<msg::DeliveredLane> partner =
        ExchangeCodes(phase, tick, lanes, policies_.at(in_use).codebook, &budget);
    action_out_.clear();
    std::size_t k = 0;
    for (const auto& o : lanes) {
      if (o.idle) continue;
      const msg::DeliveredLane& d = partner[k++];
      if (o.final_observation) continue;
      // Act with the policy of the width the partner's code arrived in.
      const Policy& act = policies_.at(largest_at_most(d.bits));
      const int code = std::min<int>(d.code, act.received_codes - 1);
      msg::ActionLane a{};
      a.episode = o.episode;
      a.step = o.step;
      a.lane = o.lane;
      a.action = static_cast<std::uint8_t>(
          act.action[static_cast<std::size_t>((o.cell - 1) * act.received_codes + code)]);
      action_out_.push_back(a);
    }
    SendActions(phase, tick);
    if (!lanes.empty()) status_.Progress(phase, lanes.back().episode, tick + 1);
    if (action_out_.empty()) {
      spdlog::info("agent {}: phase {} (evaluation) done after {} ticks", options_.id, phase.index,
                   tick + 1);
      return;
    }
  }
}

}  // namespace saic::dds
