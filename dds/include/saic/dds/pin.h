// Writers pinned (protocol layer): without DDS Security any participant on the domain may write
// well-formed samples of the run's topics, and a reader would believe them. PinnedWriters makes a
// participant's readers believe only the writers of the participants it pinned (its own and the
// peers it matched in the start handshake); every other sample is dropped before it reaches a
// reader's history, so it takes no history slot and creates no instance (a flood cannot push a
// peer's samples out of a keep-last history, nor grow a reader's memory), and it is counted as
// Reason::kForeignWriter in the process's DropLog.
//
// How: Cyclone's topic filter on sample infos (dds_set_topic_filter_extended,
// DDS_TOPIC_FILTER_SAMPLEINFO_ARG: the filter sees the writer's publication handle and runs in
// the reader's history before the sample is stored) over a set of believed publication handles;
// and a SUBSCRIPTION_MATCHED listener on the participant (inherited by every reader it creates,
// and kept when a reader sets its own listener: dds_set_listener merges the ancestors'), which
// learns each matched writer's participant before the writer's first sample can arrive (Cyclone
// 0.10.2 calls it in reader_add_connection, before the proxy writer is connected to the reader).
// The listener does not reset the status (reset_on_invoke false), so waits on the matched
// status (Reader::WaitForWriters) still wake.
//
// Only data is filtered (Cyclone filters nothing else): a dispose or unregister of a foreign
// writer still changes an instance's state. A reader that acts on instance states (the watchdog)
// asks Believes(info) of those samples too.
#pragma once

#include <dds/dds.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "saic/dds/entity.h"
#include "saic/dds/node.h"
#include "saic/dds/reader.h"
#include "saic/dds/topic.h"
#include "saic/dds/types.h"

namespace saic::dds {

// A participant's GUID (its key on the builtin topics).
using Guid = std::array<std::uint8_t, 16>;
Guid GuidOf(const dds_guid_t& g);
Guid ParticipantGuid(const Participant& participant);
std::string ToString(const Guid& g);  // 32 hex digits

// The argument of a Cyclone topic filter. Cyclone calls a topic's filter on its receive threads
// for every reader of the topic as long as that reader lives, which may be longer than the
// object that installed the filter (a node's members go before its participant; the watchdog
// reads the roster's topic). A gate is never freed (a few per process, reachable from a global,
// so no leak is reported); Close() makes every later call find no target, and waits for a call
// under way.
class FilterGate {
 public:
  // A new open gate to `target`.
  static FilterGate& Open(void* target, std::string what);
  // Inside a filter call: the target, or null once closed (then drop the sample).
  class Use {
   public:
    explicit Use(FilterGate& gate) : gate_(gate) {
      gate_.busy_.fetch_add(1);
      target_ = gate_.target_.load();
    }
    ~Use() { gate_.busy_.fetch_sub(1); }
    Use(const Use&) = delete;
    Use& operator=(const Use&) = delete;
    void* target() const { return target_; }

   private:
    FilterGate& gate_;
    void* target_;
  };
  void Close();
  const std::string& what() const { return what_; }

  FilterGate(void* target, std::string what) : target_(target), what_(std::move(what)) {}

 private:
  std::atomic<void*> target_;
  std::atomic<int> busy_{0};
  std::string what_;
};

class PinnedWriters {
 public:
  // Believes `participant`'s own writers; every reader `participant` creates from now on learns
  // its matched writers' participants. Drops are counted in `drops`. One per participant; it
  // must outlive the participant's guarded readers, and come before the participant's
  // subscribers (a subscriber made earlier does not inherit the listener: Cyclone 0.10.2).
  PinnedWriters(const Participant& participant, DropLog& drops);
  ~PinnedWriters();
  PinnedWriters(const PinnedWriters&) = delete;
  PinnedWriters& operator=(const PinnedWriters&) = delete;

  // Believe the writers of participant `guid` from now on, those already matched included.
  void Pin(const Guid& guid);
  // Stop believing them (a peer that was replaced by its restarted successor).
  void Unpin(const Guid& guid);
  bool Pinned(const Guid& guid) const;

  // Filters `topic`: a reader created with this topic entity stores only samples of believed
  // writers; the others are dropped as `what` ("codebook", ...). Call before creating readers on
  // it, and give writers a topic entity of their own (the filter applies to readers only here).
  template <DdsType T>
  void Guard(const Topic<T>& topic, std::string what) {
    GuardTopic(topic.handle(), std::move(what));
  }
  // Whether a sample's writer is believed (for samples without data: disposes, unregisters).
  bool Believes(const dds_sample_info_t& info) const;
  // The participant of a writer matched by one of this participant's readers, if known.
  std::optional<Guid> ParticipantOf(dds_instance_handle_t publication) const;

  // Whether a matched writer is alive (its liveliness lease holds; unknown ones are). Learned
  // by a LIVELINESS_CHANGED listener beside the matched one (nothing else waits on that status).
  bool Alive(dds_instance_handle_t publication) const;
  // Called (outside this object's lock) with each writer that lost its liveliness or went away.
  // Setting another (or none) waits for a call under way.
  void OnWriterLost(std::function<void(dds_instance_handle_t)> hook);

  // Samples dropped by the filters so far.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  DropLog& drops() { return drops_; }

 private:
  void GuardTopic(dds_entity_t topic, std::string what);
  static void OnMatched(dds_entity_t reader, dds_subscription_matched_status_t status, void* arg);
  static void OnLiveliness(dds_entity_t reader, dds_liveliness_changed_status_t status, void* arg);
  static bool Filter(const dds_sample_info_t* info, void* arg);
  bool Believed(dds_instance_handle_t publication) const;
  std::optional<Guid> Resolve(dds_entity_t reader, dds_instance_handle_t writer) const;

  dds_entity_t participant_;
  dds_entity_t publications_ = 0;  // the DCPSPublication builtin reader (Resolve)
  DropLog& drops_;
  mutable std::mutex mutex_;
  std::unordered_map<dds_instance_handle_t, Guid> writers_;  // matched writer -> participant
  std::unordered_set<dds_instance_handle_t> believed_;       // writers of pinned participants
  std::set<Guid> pinned_;
  std::unordered_set<dds_instance_handle_t> not_alive_;  // writers that lost liveliness
  std::mutex hook_mutex_;                                // on_lost_ and its calls
  std::function<void(dds_instance_handle_t)> on_lost_;
  std::vector<FilterGate*> gates_;  // the filters' arguments, closed first when this goes
  std::atomic<std::uint64_t> dropped_{0};
};

// Two participants claim one process of the run in the start handshake (exit 3, both named).
class DuplicateProcess : public PeerLost {
 public:
  using PeerLost::PeerLost;
};

// The run's processes as this process knows them: which participant is which process. Its
// status topic is filtered (DDS_TOPIC_FILTER_SAMPLE_SAMPLEINFO_ARG) by what each status sample
// claims:
//   * the first participant to report a status under a name of the run is that process: it is
//     pinned (PinnedWriters::Pin), so its writers are believed on every guarded topic;
//   * a status under that name from another participant is dropped (foreign_writer), unless the
//     pinned participant's status writer lost its liveliness (the process died: its 2 s lease ran
//     out): then the newcomer is its restarted successor, pinned in its place, and the old one
//     unpinned. A newcomer refused while its predecessor was still alive is remembered and
//     pinned as soon as the predecessor's status writer loses liveliness;
//   * before Handshake() ends, two live participants under one name end the start (exit 3); a
//     process that found a double of itself or of a peer stays a second first, so that every
//     process sees both.
// Statuses of names outside the run (saic-ctl, saic-web) pass only from pinned participants.
// Readers of the processes' status (the watchdog, AwaitReady) use topic(); the roster's own
// reader keeps the filter running in every process, so each one follows restarts.
class Roster {
 public:
  // `me`: this process's name; `names`: every process of the run (RunProcesses(K)'s names).
  Roster(const Participant& participant, PinnedWriters& pins, std::string me,
         std::vector<std::string> names);
  ~Roster();
  Roster(const Roster&) = delete;
  Roster& operator=(const Roster&) = delete;

  // The start handshake: waits until every other process of the run reported a status, and for
  // a short while after, so that a second claimant shows (DuplicateProcess); throws Timeout
  // naming the missing ones, Interrupted on SIGINT/SIGTERM. False when the coordinator's status
  // says DONE: the run is over (a process restarted at its end; the others may be gone).
  [[nodiscard]] bool Handshake(std::chrono::milliseconds timeout);
  // At a hold: waits until every other process's pinned participant is alive and no live
  // newcomer waits under its name (a restarted process's successor pinned in its predecessor's
  // place), so that once the run resumes no sample of the successor is refused here. Each
  // process learns of a death from its own lease timer, up to about a second apart; the
  // coordinator resumes once every process reported the hold. (An impostor under a live
  // process's name makes a hold wait until it leaves or the timeout: without DDS Security a
  // restart cannot be told from an impostor but by the predecessor's death.) Throws Timeout
  // naming the ones still not back, Interrupted on SIGINT/SIGTERM.
  void AwaitLive(std::chrono::milliseconds timeout);
  // A restarted process that writes what its peers must not miss (the coordinator's hold, its
  // codebooks) waits first until `started` + kSuccession: by then every peer's lease timer has
  // seen its predecessor die (2 s lease) and pinned it in its place, so that no sample of it is
  // refused (a refused sample is acknowledged, and a durable writer does not send it again).
  static constexpr std::chrono::milliseconds kSuccession{3500};
  static void AwaitSuccession(std::chrono::steady_clock::time_point started);
  const Topic<msg::ProcessStatus>& topic() const { return topic_; }

 private:
  struct Claim {
    Guid participant{};
    dds_instance_handle_t writer = 0;  // its status writer
    std::uint32_t pid = 0;
  };
  static bool Filter(const void* sample, const dds_sample_info_t* info, void* arg);
  bool Judge(const msg::ProcessStatus& st, dds_instance_handle_t writer);
  void Lost(dds_instance_handle_t writer);
  void NoteEnd(const std::string& name, const msg::ProcessStatus& st);  // under mutex_
  static std::string Describe(const Claim& c);

  PinnedWriters& pins_;
  Guid own_;
  std::string me_;
  std::vector<std::string> names_;
  mutable std::mutex mutex_;
  std::map<std::string, Claim> pinned_;
  std::map<std::string, Claim> waiting_;  // a successor refused while its predecessor lived
  std::vector<std::string> conflicts_;    // during the handshake
  bool started_ = false;                  // the handshake ended
  bool over_ = false;                     // the coordinator's status said DONE
  FilterGate& gate_;  // the status topic's filter argument, closed first when this goes
  Topic<msg::ProcessStatus> topic_;
  Reader<msg::ProcessStatus> reader_;
};

}  // namespace saic::dds
