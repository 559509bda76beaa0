#include "saic/dds/inbox.h"

namespace saic::dds {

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

namespace detail {

void MatchFailed(const std::string& what, std::chrono::milliseconds timeout, std::uint32_t matched,
                 std::uint32_t n) {
  // The match waits give up early on shutdown: that is no timeout.
  if (ShutdownSignal::requested()) throw Interrupted("interrupted while waiting for " + what);
  throw Timeout("no " + what + " matched within " + std::to_string(timeout.count()) + " ms (" +
                std::to_string(matched) + " of " + std::to_string(n) + ")");
}

}  // namespace detail
}  // namespace saic::dds
