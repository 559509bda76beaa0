// WaitSet: blocks until data arrives, a guard condition triggers, a timeout passes, or the
// process is asked to stop; and ShutdownSignal, which turns SIGINT/SIGTERM into that last one.
//
// Shutdown (Cyclone examples' pattern, made async-signal-safe): ShutdownSignal::Install() sets
// handlers for SIGINT and SIGTERM that only set a flag and write a byte to a pipe; a small
// relay thread reads the pipe and triggers the guard condition of every live WaitSet, so a
// blocked Wait() returns and the loop ends cleanly. Another signal more than 2 s later kills the
// process at once (duplicates within 2 s are ignored: timeout(1) and terminals signal the whole
// process group, so one Ctrl-C or one kill often arrives twice).
// Call Install() first thing in main: until then SIGINT/SIGTERM keep their default action.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <vector>

#include "saic/dds/entity.h"

namespace saic::dds {

class ShutdownSignal {
 public:
  // Installs the handlers (idempotent; re-arms them after a test's Reset()).
  static void Install();
  // A SIGINT or SIGTERM arrived (or Request() was called).
  static bool requested();
  // As if a signal had arrived: wakes every WaitSet (used by tests and by fatal errors).
  static void Request();
  // Clears the request (tests only).
  static void Reset();
  // Guard conditions triggered on shutdown (WaitSet registers its own).
  static void Register(dds_entity_t guard);
  static void Unregister(dds_entity_t guard);
};

class WaitSet : public Entity {
 public:
  // The token Wait() reports for the shutdown guard.
  static constexpr dds_attach_t kShutdown = -1;

  explicit WaitSet(const Participant& participant);
  WaitSet(WaitSet&&) = delete;
  ~WaitSet();

  // Attaches a condition or entity (a Reader's condition(), a GuardCondition's handle());
  // Wait() reports `token` when it triggers.
  void Attach(dds_entity_t condition, dds_attach_t token);
  void Detach(dds_entity_t condition);

  // Blocks until something attached triggers or `timeout` passes; returns the tokens of what
  // triggered (empty on timeout), kShutdown among them once shutdown was requested.
  const std::vector<dds_attach_t>& Wait(dds_duration_t timeout = DDS_INFINITY);
  bool shutdown() const { return ShutdownSignal::requested(); }

 private:
  GuardCondition shutdown_guard_;
  std::vector<dds_attach_t> triggered_;
  std::size_t attached_ = 0;
};

}  // namespace saic::dds
