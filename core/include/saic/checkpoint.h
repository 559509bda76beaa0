// Checkpoints (idl/checkpoint.proto): the core's state between two ticks as protobuf, and the
// store each process keeps them in.
//
// A checkpoint of tick T of a phase is the state at the start of tick T, taken by every process
// of the phase when it begins that tick and T is a multiple of the phase's interval. In lockstep
// no process can begin tick T + I before every other one has begun tick T, so the newest
// checkpoints of the processes lie within one interval of each other; a store keeps the two
// newest of its phase, and the oldest newest one is held by everyone: the point a run resumes
// from (see coordinator/coordinator_node.h). A store that writes in the background (the
// processes') counts a checkpoint only once it is on disk, one interval later at most, and
// keeps the three newest.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "checkpoint.pb.h"
#include "saic/runner.h"

namespace saic {

// 4: the environment's state no longer grows with the episodes done (a sum of the returns, and
// the length of greedy_execution_returns.csv, instead of returns and end ticks by episode);
// 3: a lane carries the streams its agents' moves slip by. A file of another format is refused
// with an error that names it and says to use another --checkpoint-dir.
inline constexpr std::uint32_t kCheckpointFormat = 4;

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

// Runs `f`; an InputError from it comes out as one line "<path>: <what>" (the path once), so a
// value that the conversions or a Restore refuse names the file it came from.
void InFile(const std::string& path, const std::function<void()>& f);

// A run state's contents, whichever process wrote it: an agent's policies (each codebook valid
// for the task, 1..2^16 received codes, an action in 0..4 for every (cell, code), one policy per
// B), the channel's settings (when it applied any: budget 1..30, probabilities in [0,1]), the
// coordinator's finished phases (distinct, tables of agent 0..2 with finite q and finite
// visit counts >= 0). The shapes of the coordinator's tables are checked where the run's
// codebooks are known. Throws InputError.
void CheckRunState(const pb::RunState& s, const Rendezvous& env);

// The identity of a run: a checkpoint or run state of another run is refused.
struct RunIdentity {
  std::uint64_t run_id = 0;
  std::uint64_t seed = 0;
  std::string config;
};

// One process's checkpoints, in <dir>/<process>/: "<purpose>-<tick>.ckpt" (binary protobuf)
// and "run.pb" (what it keeps across phases), each written with WriteFileAtomically: complete
// or absent, and on disk (data and folder fsynced) once Write or WriteRun returns. There is no
// .json beside them. Opening the store removes the temporary files a killed writer left in the
// folder (removed() lists them, for the process to log). An empty dir: disabled.
//
// In the background (`background`, the processes): Write takes the state's bytes on the
// caller's thread (so the result cannot depend on when the file lands) and a thread of the store
// writes them, so that the fsyncs stay off the lockstep path; the checkpoint counts (Latest,
// and Write's `durable` callback, which the processes report in their status) only once it is
// on disk. One write at a time: a Write while the previous one is still being written waits for
// it. So a process's newest durable checkpoint is at most one interval behind the newest it
// began, the processes' newest durable ones lie within two intervals, and the store keeps the
// three newest of its phase: the oldest newest one is still held by everyone. Bench only:
// SAIC_BENCH_SYNC_CHECKPOINTS=1 in a process's environment writes on the caller's thread as a
// store without `background` does (bench/checkpoint_cost.sh measures both ways).
class CheckpointStore {
 public:
  CheckpointStore() = default;
  CheckpointStore(const std::string& dir, std::string process, bool background = false);
  ~CheckpointStore();  // waits for the write under way
  CheckpointStore(const CheckpointStore&) = delete;
  CheckpointStore& operator=(const CheckpointStore&) = delete;
  bool enabled() const { return !dir_.empty(); }
  const std::string& process() const { return process_; }
  // The stale temporary files the constructor removed.
  const std::vector<std::string>& removed() const { return removed_; }

  // Fills in format, process and identity, writes, and keeps only the two (background: three)
  // newest checkpoints of this purpose (older ones and other purposes' go); then calls
  // `durable` with the tick (background: on the store's thread). A failure of a background
  // write is thrown by the next Write or Drain.
  void Write(const RunIdentity& run, pb::Checkpoint c,
             std::function<void(std::uint64_t tick)> durable = {});
  // Waits until every Write is on disk and its callback has run (a process calls it before it
  // reports a new control, so that no late callback reports a checkpoint for it).
  void Drain();
  // The time Write spent on its callers' threads so far (taking the bytes, waiting for the
  // previous write, and, not in the background, writing): what checkpoints cost the lockstep.
  std::chrono::nanoseconds blocked() const;
  // The newest tick held for the purpose (on disk), if any.
  std::optional<std::uint64_t> Latest(std::uint64_t purpose) const;
  // The checkpoint of (purpose, tick); throws InputError naming the file if it is missing,
  // unreadable, of another format, process, run, phase or tick.
  pb::Checkpoint Read(const RunIdentity& run, std::uint64_t purpose, std::uint64_t tick) const;
  // Read, then checked against the phase (its lanes and episodes) and handed to `restore` (the
  // FromProto conversions and the objects' Restore): every refusal, of the file or of a value
  // in it, is one InputError naming the file.
  void Resume(const RunIdentity& run, std::uint64_t purpose, std::uint64_t tick, int lanes,
              std::int64_t episodes,
              const std::function<void(const pb::Checkpoint&)>& restore) const;
  void WriteRun(const RunIdentity& run, pb::RunState s);
  // The run state, if there is one of this run (one of another run is an error: a store
  // belongs to one run).
  std::optional<pb::RunState> ReadRun(const RunIdentity& run) const;
  // The same, with `use` run on it (a refusal of a value in it names the file).
  std::optional<pb::RunState> ReadRun(const RunIdentity& run,
                                      const std::function<void(const pb::RunState&)>& use) const;
  std::string PathOf(std::uint64_t purpose, std::uint64_t tick) const;
  std::string RunPath() const;

 private:
  struct Job {
    std::string path, bytes;
    std::uint64_t purpose = 0, tick = 0;
    std::function<void(std::uint64_t)> durable;
  };
  void Land(const Job& job);  // writes the file, keeps it, retires the old ones
  void Writer();              // the background thread

  std::string dir_;
  std::string process_;
  std::size_t keep_ = 2;
  mutable std::mutex mutex_;  // held_, job_, failure_, stop_
  std::condition_variable changed_;
  std::map<std::uint64_t, std::map<std::uint64_t, std::string>> held_;  // purpose -> tick -> file
  std::vector<std::string> removed_;
  std::optional<Job> job_;  // the write under way (background)
  std::exception_ptr failure_;
  bool stop_ = false;
  std::thread writer_;
  std::chrono::nanoseconds blocked_{0};
};

}  // namespace saic
