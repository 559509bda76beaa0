// Waiting with a deadline, over any topic type (transport: nothing here knows a saic topic).
// Inbox<T> is a reader with its own wait set that takes samples until a condition holds, or
// hands them to a listener on Cyclone's receive thread; AwaitReaders / AwaitWriters wait for
// matches; AwaitListeners is the main thread's side of work done in listeners.
//
// Error policy: a wait that ends without what it waited for throws Timeout, naming what was
// awaited and for how long; SIGINT/SIGTERM (ShutdownSignal) during a wait throws Interrupted.
#pragma once

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>

#include "saic/dds/entity.h"
#include "saic/dds/error.h"
#include "saic/dds/qos.h"
#include "saic/dds/reader.h"
#include "saic/dds/topic.h"
#include "saic/dds/waitset.h"
#include "saic/dds/writer.h"

namespace saic::dds {

class Timeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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

namespace detail {
// Throws Interrupted when the wait for `what` ended because shutdown was requested, else
// Timeout with `matched` of `n`.
[[noreturn]] void MatchFailed(const std::string& what, std::chrono::milliseconds timeout,
                              std::uint32_t matched, std::uint32_t n);
}  // namespace detail

// Waits until `writer` has at least n matched readers; throws Timeout naming `what`.
template <DdsType T>
void AwaitReaders(const Writer<T>& writer, std::uint32_t n, std::chrono::milliseconds timeout,
                  const std::string& what) {
  if (!writer.WaitForReaders(n,
                             std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count()))
    detail::MatchFailed(what, timeout, writer.matched_readers(), n);
}

// Waits until `reader` has at least n matched writers; throws Timeout naming `what`.
template <DdsType T>
void AwaitWriters(const Reader<T>& reader, std::uint32_t n, std::chrono::milliseconds timeout,
                  const std::string& what) {
  if (!reader.WaitForWriters(n,
                             std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count()))
    detail::MatchFailed(what, timeout, reader.matched_writers(), n);
}

}  // namespace saic::dds
