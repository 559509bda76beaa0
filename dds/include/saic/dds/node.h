// What every saic process shares: the participant and topics of a run, inboxes that take
// samples until a condition holds (with a deadline and clean shutdown), conversions between the
// core's enums and the wire's, and the experiment config every process reads.
//
// Error policy: a peer that does not answer within the deadline is an error naming what was
// awaited (Timeout); a sample from another run or an earlier phase is dropped.
#pragma once

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "saic/checkpoint.h"
#include "saic/dds/dds.h"
#include "saic/dds/validate.h"
#include "saic/experiment.h"
#include "saic/plan.h"

namespace saic::dds {

class Timeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

msg::Scheme ToWire(Scheme s);
Scheme FromWire(msg::Scheme s);  // throws InputError for a value outside the scheme table
msg::PhaseKind ToWire(PhaseKind kind);
// The core's kind of a phase control's kind (none for a hold and the end).
std::optional<PhaseKind> CoreKind(msg::PhaseKind kind);

// A reader with its own wait set. Pump() takes every sample as it arrives and hands the valid
// ones to `consume`, until `done()` holds; it throws Timeout after `timeout` without progress
// and Interrupted on SIGINT/SIGTERM.
template <DdsType T>
class Inbox {
 public:
  Inbox(const Participant& participant, const Entity& parent, const Topic<T>& topic)
      : reader_(parent, topic), waitset_(participant), samples_(64) {
    waitset_.Attach(reader_.condition(), 1);
  }
  Inbox(const Participant& participant, const Entity& parent, const Topic<T>& topic, const Qos& qos)
      : reader_(parent, topic, qos), waitset_(participant), samples_(64) {
    waitset_.Attach(reader_.condition(), 1);
  }

  void Drain(const std::function<void(const T&)>& consume) {
    while (reader_.Take(samples_) > 0)
      for (std::size_t i = 0; i < samples_.size(); ++i)
        if (samples_.valid(i)) consume(samples_[i]);
  }

  // `idle` (optional) runs at least every 200 ms while waiting (a watchdog's check).
  void Pump(const std::function<void(const T&)>& consume, const std::function<bool()>& done,
            std::chrono::milliseconds timeout, const std::string& what,
            const std::function<void()>& idle = {}) {
    auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      Drain(consume);
      if (done()) return;
      if (idle) idle();
      auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::steady_clock::duration::zero())
        throw Timeout("no " + what + " within " + std::to_string(timeout.count()) + " ms");
      if (idle)
        left = std::min<std::chrono::steady_clock::duration>(left, std::chrono::milliseconds(200));
      const auto& fired =
          waitset_.Wait(std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
      for (dds_attach_t t : fired)
        if (t == WaitSet::kShutdown) throw Interrupted("interrupted while waiting for " + what);
    }
  }

  // From now on `consume` gets every valid sample as it arrives, on Cyclone's receive thread,
  // with `mutex` held: the step's work runs where the sample lands, with no hand-over to
  // another thread (the fast path of the per-step traffic). Anything `consume` throws is kept
  // for failure(). Drain/Pump may then only be called with `mutex` held.
  void Listen(std::mutex& mutex, std::function<void(const T&)> consume) {
    mutex_ = &mutex;
    consume_ = std::move(consume);
    dds_listener_t* l = dds_create_listener(this);
    dds_lset_data_available(l, &Inbox::OnDataAvailable);
    const dds_return_t rc = dds_set_listener(reader_.handle(), l);
    dds_delete_listener(l);
    Check(rc, "dds_set_listener", reader_.description());
    // Samples that arrived before the listener was set: no callback will come for them.
    std::lock_guard lock(mutex);
    Take();
  }
  // The first exception `consume` threw on the receive thread (null if none); call with the
  // mutex held.
  std::exception_ptr failure() const { return failure_; }

  ~Inbox() {
    // Waits for a running callback; none starts after this.
    if (consume_) (void)dds_set_listener(reader_.handle(), nullptr);
  }
  Inbox(const Inbox&) = delete;
  Inbox& operator=(const Inbox&) = delete;

  Reader<T>& reader() { return reader_; }

 private:
  static void OnDataAvailable(dds_entity_t /*reader*/, void* arg) {
    auto* self = static_cast<Inbox*>(arg);
    std::lock_guard lock(*self->mutex_);
    self->Take();
  }
  void Take() {
    try {
      Drain(consume_);
    } catch (...) {
      if (!failure_) failure_ = std::current_exception();
    }
  }

  Reader<T> reader_;
  WaitSet waitset_;
  Samples<T> samples_;
  std::mutex* mutex_ = nullptr;
  std::function<void(const T&)> consume_;
  std::exception_ptr failure_;
};

// The main thread's side of a phase whose steps run in listeners (Inbox::Listen): waits on
// `cv` with `lock` (the listeners' mutex) held until `done()`; every 200 ms at most it checks
// for shutdown (Interrupted) and calls `idle` (a watchdog); it throws Timeout naming `what()`
// when `progress()` (a step counter) did not move for `timeout`.
void AwaitListeners(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                    const std::function<bool()>& done,
                    const std::function<std::uint64_t()>& progress,
                    std::chrono::milliseconds timeout, const std::function<std::string()>& what,
                    const std::function<void()>& idle = {});

// Waits until `writer` has at least n matched readers; throws Timeout naming `what`.
template <DdsType T>
void AwaitReaders(const Writer<T>& writer, std::uint32_t n, std::chrono::milliseconds timeout,
                  const std::string& what) {
  if (!writer.WaitForReaders(n,
                             std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count()))
    throw Timeout("no " + what + " matched within " + std::to_string(timeout.count()) + " ms (" +
                  std::to_string(writer.matched_readers()) + " of " + std::to_string(n) + ")");
}

// Waits until `reader` has at least n matched writers; throws Timeout naming `what`.
template <DdsType T>
void AwaitWriters(const Reader<T>& reader, std::uint32_t n, std::chrono::milliseconds timeout,
                  const std::string& what) {
  if (!reader.WaitForWriters(n,
                             std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count()))
    throw Timeout("no " + what + " matched within " + std::to_string(timeout.count()) + " ms (" +
                  std::to_string(reader.matched_writers()) + " of " + std::to_string(n) + ")");
}

struct Phase;

// A process's status on saic_process_status (reliable, transient-local, keep-last 1): the
// coordinator starts a run only when every process says READY, i.e. has matched its peers.
class StatusReporter {
 public:
  StatusReporter(const Participant& participant, std::string name, msg::Role role, int agent_id);
  void Report(msg::ProcessState state, const std::string& detail = "");
  // While a phase runs: at most about once a second, with the phase, the episodes finished (or
  // begun) and the lockstep steps per second since the last report.
  void Progress(const Phase& phase, std::uint64_t episode, std::uint64_t ticks);
  // The detail of the progress reports from now on (e.g. the samples dropped so far).
  void SetDetail(std::string detail) {
    std::lock_guard lock(mutex_);
    detail_ = std::move(detail);
  }
  // What every report from now on says of the process's place in the run: the last phase
  // control taken and the newest checkpoint held of the phase `purpose` (tick: none held).
  void SetCheckpoint(std::uint32_t control_index, std::uint64_t purpose,
                     std::optional<std::uint64_t> tick);
  std::uint64_t incarnation() const { return incarnation_; }
  // Writes the last report again if none went out for a second: a process that waits (between
  // phases, in a hold) keeps telling it is there, so a watcher that saw its liveliness lapse
  // (a lease missed on a loaded machine) sees it back. Thread-safe, as are the others.
  void Refresh();

 private:
  void Fill(msg::ProcessStatus& st) const;
  void Send(const msg::ProcessStatus& st);  // under mutex_
  std::mutex mutex_;
  msg::ProcessStatus sent_{};
  bool have_sent_ = false;
  std::chrono::steady_clock::time_point sent_at_{};
  std::string detail_;
  std::uint64_t incarnation_;
  std::uint32_t control_index_ = 0;
  std::uint64_t checkpoint_purpose_ = 0;
  std::optional<std::uint64_t> checkpoint_tick_;
  std::chrono::steady_clock::time_point last_{};
  std::uint64_t last_ticks_ = 0;
  std::uint32_t last_phase_ = 0;
  Topic<msg::ProcessStatus> topic_;
  Writer<msg::ProcessStatus> writer_;
  std::string name_;
  msg::Role role_;
  int agent_id_;
};

// The samples a process refuses (saic/dds/validate.h): counted by reason, logged without
// flooding (the first of each reason, then a line per reason at most every 10 s), and shown in
// the process's status detail ("dropped 12: lane_out_of_range 12"), which `saic-ctl status`
// prints. Not thread-safe: use it under the lock of the listeners that call it.
class DropLog {
 public:
  DropLog(std::string who, StatusReporter& status) : who_(std::move(who)), status_(status) {}
  // True when `v` is ok; otherwise counts and logs the drop of `what` and returns false.
  bool Keep(const Verdict& v, std::string_view what);
  std::uint64_t total() const { return counter_.total(); }
  std::string Summary() const { return counter_.Summary(); }

 private:
  std::string who_;
  StatusReporter& status_;
  DropCounter counter_;
};

// A process the run needs is gone: its status writer lost liveliness (killed, crashed, hung).
class PeerLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Watches the processes' status instances: Check() throws PeerLost naming the first watched
// process whose status writer stayed not alive (its 2 s liveliness lease expired, or it
// disposed its status) for `grace`; a status sample of that process meanwhile (it came back,
// e.g. after a network cut) clears it. So a killed process is named about lease + grace after
// its death.
//
// A process that comes back as a new incarnation (restarted: its state is its checkpoints') is
// reported by Check() as PeerRestarted, once. The newest status of each watched process is
// kept (Latest).
class PeerRestarted : public PeerLost {
 public:
  using PeerLost::PeerLost;
};

class Watchdog {
 public:
  Watchdog(const Participant& participant, std::vector<std::string> names,
           std::chrono::milliseconds grace = std::chrono::seconds(5));
  void Check();
  // Waits until `name`'s status is alive again (throws Timeout after `timeout`).
  void AwaitBack(const std::string& name, std::chrono::milliseconds timeout);
  // The newest status sample of a watched process, if any came from its current incarnation.
  const msg::ProcessStatus* Latest(const std::string& name) const;
  bool Alive(const std::string& name) const { return lost_.count(name) == 0; }

 private:
  void Take();
  struct Lost {
    std::chrono::steady_clock::time_point since;
    bool disposed = false;
  };
  Topic<msg::ProcessStatus> topic_;
  Reader<msg::ProcessStatus> reader_;
  Samples<msg::ProcessStatus> samples_;
  std::vector<std::string> names_;
  std::chrono::milliseconds grace_;
  std::map<std::string, Lost> lost_;
  std::map<std::string, msg::ProcessStatus> latest_;
  std::map<std::string, std::uint64_t> incarnation_;
  std::vector<std::string> restarted_;
};

// Waits until every named process reported READY (or later states); throws Timeout naming the
// ones missing.
void AwaitReady(const Participant& participant, const std::vector<std::string>& names,
                std::chrono::milliseconds timeout);

// The phase a PhaseControl sample asks for, in the core's terms.
struct Phase {
  std::uint64_t run_id = 0;
  std::uint32_t index = 0;
  msg::PhaseKind kind = saic_msg_PHASE_NONE;
  Scheme scheme = Scheme::kCentralized;
  int bits = 0;
  std::int64_t episodes = 0;
  int lanes = 1;
  std::uint64_t seed = 0;
  std::uint64_t purpose = 0;
  std::uint64_t first_tick = 0;        // resumed from the checkpoints of this step (0: fresh)
  std::uint64_t checkpoint_every = 0;  // checkpoint interval in steps (0: none)
  std::string config;                  // the experiment config's name
  bool hold() const { return kind == saic_msg_PHASE_NONE; }
  // A checkpoint is due at the start of phase step `step` (steps counted from the phase's
  // beginning, first_tick + the control's tick): a multiple of the interval, after the start.
  bool CheckpointDue(std::uint64_t step) const {
    return checkpoint_every > 0 && step > first_tick && step % checkpoint_every == 0;
  }
};
Phase FromWire(const msg::PhaseControl& c);
// "none", "centralized", "full_information", "decentralized", "evaluation", "done" ("?").
const char* PhaseKindName(int kind);

// Whose checkpoints fit a phase.
inline RunIdentity Identity(const Phase& p) { return {p.run_id, p.seed, p.config}; }
// A checkpoint of the phase at the start of its step `step`, its state still to be filled in.
inline pb::Checkpoint CheckpointOf(const Phase& p, std::uint64_t step) {
  pb::Checkpoint c;
  c.set_purpose(p.purpose);
  c.set_tick(step);
  c.set_lanes(p.lanes);
  c.set_episodes(p.episodes);
  return c;
}
// How long a process waits for a silent peer within a phase: a resumable phase (one with
// checkpoints) outwaits a peer's restart, since the coordinator holds and resumes the run.
inline std::chrono::milliseconds StepTimeout(const Phase& p, std::chrono::milliseconds timeout) {
  return p.checkpoint_every > 0
             ? std::max<std::chrono::milliseconds>(timeout, std::chrono::minutes(10))
             : timeout;
}
// The USER_DATA of the coordinator's observations reader of the centralized phase `index`
// (a new reader per phase control): the environment writes the phase's first step only once
// its writer in every agent partition matched that very reader (Writer::WaitForTaggedReader).
inline std::string CentralObservationsTag(std::uint32_t index) {
  return "saic coordinator observations, phase " + std::to_string(index);
}
// Whether a process skips `next`, the control it takes: its first control (`first`, cleared
// by every call), when it resumes a phase from a checkpoint (first_tick > 0) and is no hold. A
// process that gets such a control first was restarted into that phase; the checkpoint named
// may be gone already, and the coordinator, which noticed the restart, holds the run and then
// names the checkpoint to resume from. Logs the skip, naming `who`.
bool SkipsResumeAfterRestart(bool& first, const Phase& next, const std::string& who);
// A newer phase control arrived while a phase ran (a hold, a resume, or the end).
struct Superseded {
  std::uint32_t by = 0;
};
msg::PhaseControl ToWire(const Phase& p, const std::string& config_name);

// PhaseOptions of a phase (records kept; no progress callback; the visit tail of its kind).
PhaseOptions Options(const Phase& p, const ExperimentParams& params);

// The learner rules of a phase kind (plan.h's LearnerOf).
const LearnerParams& PhaseLearner(const ExperimentParams& params, msg::PhaseKind kind);

}  // namespace saic::dds
