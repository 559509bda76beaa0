// The fixed small phase the checkpoint fuzzers restore into, and the seeds made from it: a
// 4x4 grid (goal 6, step cap 10), 3 lanes, 60 episodes, a decentralized phase of lenient UCB
// learners over a 1-bit code and an erasure channel, and a centralized UCB phase, both stopped
// at tick 40 (purpose 77, run 1, seed 9, config "small"). As the processes do: the environment
// restores a PhaseRun, agent1 its learner, the channel its streams and counters, the
// coordinator the centralized learner (core/include/saic/checkpoint.h).
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>

#include "saic/checkpoint.h"
#include "saic/runner.h"

namespace saic::fuzz {

inline constexpr int kLanes = 3;
inline constexpr std::int64_t kEpisodes = 60;
inline constexpr std::uint64_t kPurpose = 77, kTick = 40;
inline const RunIdentity kRun{1, 9, "small"};
inline const std::array<const char*, 4> kProcesses = {"environment", "agent1", "channel",
                                                      "coordinator"};

inline Rendezvous CaseEnv() {
  EnvironmentParams e;
  e.grid = 4;
  e.goal = 6;
  e.step_cap = 10;
  return Rendezvous(e);
}

inline PhaseOptions CaseOptions() {
  PhaseOptions o;
  o.episodes = kEpisodes;
  o.lanes = kLanes;
  o.seed = kRun.seed;
  o.purpose = kPurpose;
  return o;
}

inline LearnerParams CaseLearner(const Rendezvous& env, bool lenient) {
  LearnerParams p;
  p.gamma = env.gamma();
  if (lenient) p.update = UpdateRule::kLenient;
  return p;
}

inline std::array<Codebook, kNumAgents> CaseCodebooks(const Rendezvous& env) {
  std::array<Codebook, kNumAgents> c;
  for (auto& cb : c) {
    cb.bits = 1;
    for (int x = 0; x < env.num_cells(); ++x) cb.code.push_back(x % 2);
  }
  return c;
}

inline constexpr ChannelParams kCaseChannel{.budget = 1, .erasure = 0.1};

// The objects of the phase, fresh: the decentralized ones, or (coordinator) the centralized.
struct CaseObjects {
  explicit CaseObjects(bool centralized) {
    if (centralized) {
      central = std::make_unique<CentralizedTeam>(env, CaseLearner(env, false), opt);
      central_run = std::make_unique<PhaseRun<CentralizedTeam>>(env, *central, opt);
    } else {
      team = std::make_unique<DecentralizedTeam>(env, CaseCodebooks(env), CaseLearner(env, true),
                                                 opt, kCaseChannel);
      run = std::make_unique<PhaseRun<DecentralizedTeam>>(env, *team, opt);
    }
  }
  Rendezvous env = CaseEnv();
  PhaseOptions opt = CaseOptions();
  std::unique_ptr<DecentralizedTeam> team;
  std::unique_ptr<PhaseRun<DecentralizedTeam>> run;
  std::unique_ptr<CentralizedTeam> central;
  std::unique_ptr<PhaseRun<CentralizedTeam>> central_run;

  // What process `who` restores from a checkpoint (throws InputError).
  void Restore(const std::string& who, const pb::Checkpoint& c) {
    if (who == "environment") {
      if (!c.has_environment()) throw InputError("not an environment checkpoint");
      run->Restore(FromProto(c.environment()));
    } else if (who == "channel") {
      if (!c.has_channel()) throw InputError("not a channel checkpoint");
      team->lane_channel().Restore(FromProto(c.channel()));
    } else if (who == "agent1") {
      if (!c.has_team()) throw InputError("not a learner checkpoint");
      team->agent(0).Restore(FromProto(c.team()));
    } else {
      if (!c.has_team()) throw InputError("not a learner checkpoint");
      central->Restore(FromProto(c.team()));
    }
  }
};

// The good checkpoints of every process at kTick (format, process and identity not yet set:
// CheckpointStore::Write fills them in).
inline std::map<std::string, pb::Checkpoint> CaseCheckpoints() {
  CaseObjects o(false), cen(true);
  for (std::uint64_t t = 0; t < kTick; ++t) {
    o.run->Step();
    cen.central_run->Step();
  }
  std::map<std::string, pb::Checkpoint> out;
  for (const char* who : kProcesses) {
    pb::Checkpoint& c = out[who];
    c.set_purpose(kPurpose);
    c.set_tick(kTick);
    c.set_lanes(kLanes);
    c.set_episodes(kEpisodes);
  }
  ToProto(o.run->snapshot(), out["environment"].mutable_environment());
  ToProto(o.team->agent(0).snapshot(), out["agent1"].mutable_team());
  ToProto(o.team->lane_channel().snapshot(), out["channel"].mutable_channel());
  ToProto(cen.central->snapshot(), out["coordinator"].mutable_team());
  return out;
}

}  // namespace saic::fuzz
