#include "saic/dds/node.h"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cstring>
#include <set>

#include "saic/check.h"

namespace saic::dds {

msg::Scheme ToWire(Scheme s) {
  static_assert(static_cast<int>(Scheme::kCentralized) == saic_msg_SCHEME_CENTRALIZED &&
                static_cast<int>(Scheme::kSaic) == saic_msg_SCHEME_SAIC &&
                static_cast<int>(Scheme::kCic) == saic_msg_SCHEME_CIC &&
                static_cast<int>(Scheme::kNoComm) == saic_msg_SCHEME_NOCOMM &&
                static_cast<int>(Scheme::kPac) == saic_msg_SCHEME_PAC &&
                static_cast<int>(Scheme::kFullInformation) == saic_msg_SCHEME_FULL_INFORMATION);
  return static_cast<msg::Scheme>(static_cast<int>(s));
}

Scheme FromWire(msg::Scheme s) {
  const int v = static_cast<int>(s);
  if (v < 0 || v > static_cast<int>(Scheme::kFullInformation))
    throw InputError("scheme " + std::to_string(v) + " on the wire is unknown");
  return static_cast<Scheme>(v);
}

Phase FromWire(const msg::PhaseControl& c) {
  Phase p;
  p.run_id = c.run_id;
  p.index = c.phase_index;
  p.kind = c.kind;
  p.scheme = FromWire(c.scheme);
  p.bits = c.bits;
  p.episodes = static_cast<std::int64_t>(c.episodes);
  p.lanes = c.lanes;
  p.seed = c.seed;
  p.purpose = c.purpose;
  if (p.kind != saic_msg_PHASE_DONE && (p.episodes < 1 || p.lanes < 1 || p.lanes > msg::kMaxLanes))
    throw InputError("phase control " + std::to_string(p.index) + ": episodes " +
                     std::to_string(p.episodes) + ", lanes " + std::to_string(p.lanes) +
                     " out of range");
  return p;
}

msg::PhaseControl ToWire(const Phase& p, const std::string& config_name) {
  msg::PhaseControl c{};
  c.run_id = p.run_id;
  c.phase_index = p.index;
  c.kind = p.kind;
  c.scheme = ToWire(p.scheme);
  c.bits = static_cast<std::uint8_t>(p.bits);
  c.episodes = static_cast<std::uint64_t>(p.episodes);
  c.lanes = static_cast<std::uint16_t>(p.lanes);
  c.seed = p.seed;
  c.purpose = p.purpose;
  std::strncpy(c.config, config_name.c_str(), sizeof c.config - 1);
  return c;
}

void AwaitListeners(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                    const std::function<bool()>& done,
                    const std::function<std::uint64_t()>& progress,
                    std::chrono::milliseconds timeout, const std::function<std::string()>& what,
                    const std::function<void()>& idle) {
  std::uint64_t seen = progress();
  auto moved = std::chrono::steady_clock::now();
  while (!cv.wait_for(lock, std::chrono::milliseconds(200), done)) {
    if (ShutdownSignal::requested()) throw Interrupted("interrupted while waiting for " + what());
    if (idle) {
      lock.unlock();  // the listeners go on while the watchdog looks
      try {
        idle();
      } catch (...) {
        lock.lock();
        throw;
      }
      lock.lock();
    }
    const auto now = std::chrono::steady_clock::now();
    if (const std::uint64_t p = progress(); p != seen) {
      seen = p;
      moved = now;
    } else if (now - moved >= timeout) {
      throw Timeout("no " + what() + " within " + std::to_string(timeout.count()) + " ms");
    }
  }
}

PhaseOptions Options(const Phase& p, double visit_tail_fraction) {
  PhaseOptions o;
  o.episodes = p.episodes;
  o.lanes = p.lanes;
  o.seed = p.seed;
  o.purpose = p.purpose;
  o.visit_tail_fraction = visit_tail_fraction;
  return o;
}

const LearnerParams& PhaseLearner(const ExperimentParams& params, msg::PhaseKind kind) {
  switch (kind) {
    case saic_msg_PHASE_CENTRALIZED: return params.centralized;
    case saic_msg_PHASE_FULL_INFORMATION: return params.full_information;
    default: return params.decentralized;
  }
}

StatusReporter::StatusReporter(const Participant& participant, std::string name, msg::Role role,
                               int agent_id)
    : topic_(MakeTopic<msg::ProcessStatus>(participant)),
      writer_(participant, topic_),
      name_(std::move(name)),
      role_(role),
      agent_id_(agent_id) {}

void StatusReporter::Report(msg::ProcessState state, const std::string& detail) {
  msg::ProcessStatus st{};
  std::strncpy(st.name, name_.c_str(), sizeof st.name - 1);
  st.role = role_;
  st.agent_id = static_cast<std::uint16_t>(agent_id_);
  st.pid = static_cast<std::uint32_t>(::getpid());
  st.state = state;
  std::strncpy(st.detail, detail.c_str(), sizeof st.detail - 1);
  writer_.Write(st);
}

Watchdog::Watchdog(const Participant& participant, std::vector<std::string> names,
                   std::chrono::milliseconds grace)
    : topic_(MakeTopic<msg::ProcessStatus>(participant)),
      reader_(participant, topic_),
      samples_(32),
      names_(std::move(names)),
      grace_(grace) {}

void Watchdog::Check() {
  const auto now = std::chrono::steady_clock::now();
  while (reader_.Take(samples_) > 0)
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      const std::string name = samples_[i].name;  // key fields are set in invalid samples too
      if (std::find(names_.begin(), names_.end(), name) == names_.end()) continue;
      const auto state = samples_.info(i).instance_state;
      if (state == DDS_IST_ALIVE) {
        if (lost_.erase(name) > 0) spdlog::info("{} is back (its status is alive again)", name);
        continue;
      }
      if (lost_.count(name) == 0) {
        spdlog::warn("{}'s status lost liveliness; waiting {} ms for it to come back", name,
                     grace_.count());
        lost_[name] = {now, state == DDS_IST_NOT_ALIVE_DISPOSED};
      }
    }
  for (const auto& [name, lost] : lost_)
    if (now - lost.since >= grace_)
      throw PeerLost(name + " is gone (its status lost liveliness" +
                     (lost.disposed ? ", disposed" : "") + ", not back within " +
                     std::to_string(grace_.count()) + " ms)");
}

void StatusReporter::Progress(const Phase& phase, std::uint64_t episode, std::uint64_t ticks) {
  const auto now = std::chrono::steady_clock::now();
  if (phase.index != last_phase_) last_ticks_ = 0, last_phase_ = phase.index;
  if (now - last_ < std::chrono::seconds(1)) return;
  const double dt = std::chrono::duration<double>(now - last_).count();
  msg::ProcessStatus st{};
  std::strncpy(st.name, name_.c_str(), sizeof st.name - 1);
  st.role = role_;
  st.agent_id = static_cast<std::uint16_t>(agent_id_);
  st.pid = static_cast<std::uint32_t>(::getpid());
  st.run_id = phase.run_id;
  st.phase_index = phase.index;
  st.kind = phase.kind;
  st.episode = episode;
  st.steps_per_s = last_.time_since_epoch().count() > 0 && ticks >= last_ticks_
                       ? static_cast<double>(ticks - last_ticks_) / dt
                       : 0.0;
  st.state = saic_msg_STATE_RUNNING;
  std::strncpy(st.detail, detail_.c_str(), sizeof st.detail - 1);
  writer_.Write(st);
  last_ = now;
  last_ticks_ = ticks;
}

bool DropLog::Keep(const Verdict& v, std::string_view what) {
  if (v.ok()) return true;
  if (counter_.Count(v.reason))
    spdlog::warn("{}: dropped {}: {} ({})", who_, what, v.text, counter_.Describe(v.reason));
  status_.SetDetail("dropped " + std::to_string(counter_.total()) + ": " + counter_.Summary());
  return false;
}

void AwaitReady(const Participant& participant, const std::vector<std::string>& names,
                std::chrono::milliseconds timeout) {
  Topic<msg::ProcessStatus> topic = MakeTopic<msg::ProcessStatus>(participant);
  Inbox<msg::ProcessStatus> inbox(participant, participant, topic);
  std::set<std::string> ready;
  try {
    inbox.Pump(
        [&](const msg::ProcessStatus& st) {
          if (st.state == saic_msg_STATE_READY || st.state == saic_msg_STATE_RUNNING)
            ready.insert(st.name);
        },
        [&] {
          for (const auto& n : names)
            if (!ready.count(n)) return false;
          return true;
        },
        timeout, "READY status");
  } catch (const Timeout&) {
    std::string missing;
    for (const auto& n : names)
      if (!ready.count(n)) missing += (missing.empty() ? "" : ", ") + n;
    throw Timeout("not ready within " + std::to_string(timeout.count()) + " ms: " + missing);
  }
}

}  // namespace saic::dds
