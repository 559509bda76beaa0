// Checkpoints (idl/checkpoint.proto): the core's state between two ticks as protobuf, and the
// store each process keeps them in.
//
// A checkpoint of tick T of a phase is the state at the start of tick T, taken by every process
// of the phase when it begins that tick and T is a multiple of the phase's interval. In lockstep
// no process can begin tick T + I before every other one has begun tick T, so the newest
// checkpoints of the processes lie within one interval of each other; a store keeps the two
// newest of its phase, and the oldest newest one is held by everyone: the point a run resumes
// from (see coordinator/coordinator_node.h).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "checkpoint.pb.h"
#include "saic/runner.h"

namespace saic {

inline constexpr std::uint32_t kCheckpointFormat = 1;

void ToProto(const Rng::State& s, pb::RngState* out);
Rng::State FromProto(const pb::RngState& s);  // throws InputError unless 4 words, not all 0
void ToProto(const TabularQ::Snapshot& s, pb::LearnerState* out);
TabularQ::Snapshot FromProto(const pb::LearnerState& s);
void ToProto(const TeamSnapshot& s, pb::TeamState* out);
TeamSnapshot FromProto(const pb::TeamState& s);
void ToProto(const LaneChannel::Snapshot& s, pb::ChannelState* out);
LaneChannel::Snapshot FromProto(const pb::ChannelState& s);
void ToProto(const PhaseRunSnapshot& s, pb::PhaseRunState* out);
PhaseRunSnapshot FromProto(const pb::PhaseRunState& s);  // shapes are checked by Restore

// The identity of a run: a checkpoint or run state of another run is refused.
struct RunIdentity {
  std::uint64_t run_id = 0;
  std::uint64_t seed = 0;
  std::string config;
};

// One process's checkpoints, in <dir>/<process>/: "<purpose>-<tick>.ckpt" (binary protobuf,
// written atomically) and "run.pb" (what it keeps across phases). An empty dir: disabled.
class CheckpointStore {
 public:
  CheckpointStore() = default;
  CheckpointStore(const std::string& dir, std::string process);
  bool enabled() const { return !dir_.empty(); }
  const std::string& process() const { return process_; }

  // Fills in format, process and identity, writes, and keeps only the two newest checkpoints
  // of this purpose (older ones and other purposes' go).
  void Write(const RunIdentity& run, pb::Checkpoint c);
  // The newest tick held for the purpose, if any.
  std::optional<std::uint64_t> Latest(std::uint64_t purpose) const;
  // The checkpoint of (purpose, tick); throws InputError naming the file if it is missing,
  // unreadable, of another format, process, run, phase or tick.
  pb::Checkpoint Read(const RunIdentity& run, std::uint64_t purpose, std::uint64_t tick) const;
  void WriteRun(const RunIdentity& run, pb::RunState s);
  // The run state, if there is one of this run (one of another run is an error: a store
  // belongs to one run).
  std::optional<pb::RunState> ReadRun(const RunIdentity& run) const;
  std::string PathOf(std::uint64_t purpose, std::uint64_t tick) const;

 private:
  std::string dir_;
  std::string process_;
  std::map<std::uint64_t, std::map<std::uint64_t, std::string>> held_;  // purpose -> tick -> file
};

}  // namespace saic
