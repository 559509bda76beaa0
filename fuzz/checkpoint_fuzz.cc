// libFuzzer targets for the checkpoint readers (core/src/checkpoint.cc), SAIC_CHECKPOINT_KIND
// naming the function below (fuzz/CMakeLists.txt):
//   Checkpoint: the input is a checkpoint file of the fixed phase of checkpoint_case.h, read
//     with CheckpointStore::Resume by the process its `process` field names (environment
//     otherwise) and restored into fresh objects of that phase;
//   RunState: the input is a run state file, read with CheckpointStore::ReadRun and checked
//     with CheckRunState against the 4x4 task.
// Either it is accepted, or one InputError names the file. What was accepted must work: the
// restored phase steps to its end (the environment's, with a fresh team), a restored learner
// acts and learns through a fresh phase and its greedy policy is in range; an accepted run
// state's policies index within their tables. Any other exception, a crash or undefined
// behaviour (ASan, UBSan) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "checkpoint_case.h"
#include "saic/check.h"
#include "saic/checkpoint.h"

namespace {

namespace fs = std::filesystem;
using namespace saic;
using namespace saic::fuzz;

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "checkpoint reader: %s\n", what.c_str());
  std::abort();
}

// One folder per fuzzing process (libFuzzer's -jobs run several).
const std::string& Dir() {
  static const std::string dir =
      (fs::temp_directory_path() / ("saic_fuzz_ckpt_" + std::to_string(::getpid()))).string();
  return dir;
}

void Write(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) Finding("cannot write " + path);
}

template <class F>
bool Reads(const std::string& path, F&& read) {
  try {
    read();
    return true;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    if (msg.rfind(path + ":", 0) != 0) Finding("the error does not name the file: \"" + msg + "\"");
    if (msg.find('\n') != std::string::npos) Finding("the error is not one line: \"" + msg + "\"");
    return false;
  } catch (const std::exception& e) {
    Finding(std::string("an exception other than InputError: ") + e.what());
  }
}

void ExpectGreedyInRange(const TabularQ& q) {
  Rng rng = Rng::Stream(1, 2, 3, 4);
  for (int a : q.GreedyPolicy(rng))
    if (a < 0 || a >= q.num_actions()) Finding("a restored table's greedy action is out of range");
}

[[maybe_unused]] void Checkpoint(const std::uint8_t* data, std::size_t size) {
  std::string who = "environment";
  pb::Checkpoint probe;
  if (probe.ParseFromArray(data, static_cast<int>(size)))
    for (const char* p : kProcesses)
      if (probe.process() == p) who = p;
  const CheckpointStore store(Dir(), who);
  const std::string path = store.PathOf(kPurpose, kTick);
  Write(path, data, size);
  CaseObjects o(who == "coordinator");
  if (!Reads(path, [&] {
        store.Resume(kRun, kPurpose, kTick, kLanes, kEpisodes,
                     [&](const pb::Checkpoint& c) { o.Restore(who, c); });
      }))
    return;
  try {  // what was accepted works
    if (who == "environment") {
      while (o.run->Step()) {
      }
    } else if (who == "coordinator") {
      ExpectGreedyInRange(o.central->learner());
      PhaseRun<CentralizedTeam> fresh(o.env, *o.central, o.opt);
      for (int k = 0; k < 30 && fresh.Step(); ++k) {
      }
    } else {
      ExpectGreedyInRange(o.team->learner(0));
      PhaseRun<DecentralizedTeam> fresh(o.env, *o.team, o.opt);
      for (int k = 0; k < 30 && fresh.Step(); ++k) {
      }
    }
  } catch (const std::exception& e) {
    Finding(std::string("accepted, yet the phase fails: ") + e.what());
  }
}

[[maybe_unused]] void RunState(const std::uint8_t* data, std::size_t size) {
  const CheckpointStore store(Dir(), "agent1");
  Write(store.RunPath(), data, size);
  const Rendezvous env = CaseEnv();
  std::optional<pb::RunState> rs;
  if (!Reads(store.RunPath(), [&] {
        rs = store.ReadRun(kRun, [&](const pb::RunState& s) { CheckRunState(s, env); });
      }))
    return;
  if (!rs) Finding("a run state file that is there was not read");
  for (const auto& p : rs->policies()) {  // as the agent uses it: action[cell * codes + code]
    Codebook cb;
    cb.bits = static_cast<int>(p.bits());
    cb.code.assign(p.code().begin(), p.code().end());
    for (int cell = 0; cell < env.num_cells(); ++cell) {
      const int code = cb.Encode(cell);
      if (code < 0 || code >= cb.num_codes()) Finding("an accepted policy's code is out of range");
      for (unsigned r = 0; r < p.received_codes(); ++r) {
        const std::size_t at = static_cast<std::size_t>(cell) * p.received_codes() + r;
        if (at >= static_cast<std::size_t>(p.action_size()) || p.action(static_cast<int>(at)) >= 5)
          Finding("an accepted policy's action table is short or out of range");
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  SAIC_CHECKPOINT_KIND(data, size);
  return 0;
}
