#include "saic/dds/waitset.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <ctime>
#include <mutex>
#include <thread>

#include "saic/dds/error.h"
#include "saic/dds/writer.h"

namespace saic::dds {

// --- ShutdownSignal ------------------------------------------------------------------------

namespace {

constexpr std::int64_t kForceAfterNs = 2'000'000'000;
std::atomic<bool> g_requested{false};
std::atomic<int> g_pipe_write{-1};
std::atomic<std::int64_t> g_first_signal_ns{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
              std::atomic<std::int64_t>::is_always_lock_free);

std::int64_t MonotonicNs() {  // clock_gettime is async-signal-safe
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

extern "C" void OnShutdownSignal(int sig) {
  const std::int64_t now = MonotonicNs();
  if (g_requested.exchange(true)) {
    // A signal often arrives twice at once (timeout(1) and terminals signal the whole process
    // group): only a second one a while after the first means "stop now".
    if (now - g_first_signal_ns.load() > kForceAfterNs) {
      std::signal(sig, SIG_DFL);
      std::raise(sig);
    }
    return;
  }
  g_first_signal_ns.store(now);
  const int fd = g_pipe_write.load();
  if (fd >= 0) {
    const char byte = 's';
    [[maybe_unused]] const ssize_t n = write(fd, &byte, 1);
  }
}

// Reads the pipe and triggers the registered guard conditions outside the signal handler.
class Relay {
 public:
  static Relay& Get() {
    static Relay relay;
    return relay;
  }
  void Start() {
    std::lock_guard lock(mu_);
    if (thread_.joinable()) return;
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw Error("pipe2", DDS_RETCODE_ERROR, "the shutdown relay");
    read_fd_ = fds[0];
    g_pipe_write.store(fds[1]);
    thread_ = std::thread([this] { Run(); });
  }
  void Register(dds_entity_t guard) {
    std::lock_guard lock(mu_);
    guards_.push_back(guard);
    if (g_requested.load()) (void)dds_set_guardcondition(guard, true);
  }
  void Unregister(dds_entity_t guard) {
    std::lock_guard lock(mu_);
    std::erase(guards_, guard);
  }
  void TriggerAll() {
    std::lock_guard lock(mu_);
    for (const dds_entity_t g : guards_) (void)dds_set_guardcondition(g, true);
  }
  void ClearAll() {
    std::lock_guard lock(mu_);
    for (const dds_entity_t g : guards_) (void)dds_set_guardcondition(g, false);
  }
  ~Relay() {
    const int fd = g_pipe_write.exchange(-1);
    if (thread_.joinable()) {
      const char quit = 'q';
      [[maybe_unused]] const ssize_t n = write(fd, &quit, 1);
      thread_.join();
    }
    if (fd >= 0) close(fd);
    if (read_fd_ >= 0) close(read_fd_);
  }

 private:
  Relay() = default;
  void Run() {
    while (true) {
      char byte = 0;
      const ssize_t n = read(read_fd_, &byte, 1);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0 || byte == 'q') return;
      TriggerAll();
    }
  }
  std::mutex mu_;
  std::vector<dds_entity_t> guards_;
  std::thread thread_;
  int read_fd_ = -1;
};

}  // namespace

void ShutdownSignal::Install() {
  Relay::Get().Start();
  struct sigaction sa {};
  sa.sa_handler = OnShutdownSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool ShutdownSignal::requested() { return g_requested.load(); }

void ShutdownSignal::Request() {
  if (!g_requested.exchange(true)) g_first_signal_ns.store(MonotonicNs());
  Relay::Get().TriggerAll();
}

void ShutdownSignal::Reset() {
  g_requested.store(false);
  Relay::Get().ClearAll();
}

void ShutdownSignal::Register(dds_entity_t guard) { Relay::Get().Register(guard); }
void ShutdownSignal::Unregister(dds_entity_t guard) { Relay::Get().Unregister(guard); }

// --- WaitSet -------------------------------------------------------------------------------

WaitSet::WaitSet(const Participant& participant)
    : Entity(0, "waitset"), shutdown_guard_(participant) {
  Adopt(Check(dds_create_waitset(participant.handle()), "dds_create_waitset", description()));
  Attach(shutdown_guard_.handle(), kShutdown);
  ShutdownSignal::Register(shutdown_guard_.handle());
}

WaitSet::~WaitSet() {
  ShutdownSignal::Unregister(shutdown_guard_.handle());
  Close();
}

void WaitSet::Attach(dds_entity_t condition, dds_attach_t token) {
  Check(dds_waitset_attach(handle(), condition, token), "dds_waitset_attach",
        description() + " (attaching entity " + std::to_string(condition) + ")");
  ++attached_;
  triggered_.reserve(attached_);
}

void WaitSet::Detach(dds_entity_t condition) {
  Check(dds_waitset_detach(handle(), condition), "dds_waitset_detach",
        description() + " (detaching entity " + std::to_string(condition) + ")");
  --attached_;
}

const std::vector<dds_attach_t>& WaitSet::Wait(dds_duration_t timeout) {
  triggered_.resize(attached_);
  const dds_return_t n =
      Check(dds_waitset_wait(handle(), triggered_.data(), triggered_.size(), timeout),
            "dds_waitset_wait", description());
  triggered_.resize(std::min(static_cast<std::size_t>(n), attached_));
  return triggered_;
}

// --- waiting for matches -------------------------------------------------------------------

namespace detail {

std::uint32_t MatchedReaders(const Entity& writer) {
  dds_publication_matched_status_t s{};
  Check(dds_get_publication_matched_status(writer.handle(), &s),
        "dds_get_publication_matched_status", writer.description());
  return s.current_count;
}

std::uint32_t MatchedWriters(const Entity& reader) {
  dds_subscription_matched_status_t s{};
  Check(dds_get_subscription_matched_status(reader.handle(), &s),
        "dds_get_subscription_matched_status", reader.description());
  return s.current_count;
}

std::vector<std::string> MatchedReaderUserData(const Entity& writer) {
  std::vector<dds_instance_handle_t> handles(8);
  while (true) {
    const dds_return_t n =
        Check(dds_get_matched_subscriptions(writer.handle(), handles.data(), handles.size()),
              "dds_get_matched_subscriptions", writer.description());
    // n is the number matched, which may exceed the room given: then ask again with more.
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));
  }
  std::vector<std::string> out;
  out.reserve(handles.size());
  for (dds_instance_handle_t h : handles) {
    // Null when the reader went away since the list was made.
    dds_builtintopic_endpoint_t* e = dds_get_matched_subscription_data(writer.handle(), h);
    if (e == nullptr) continue;
    out.push_back(Qos::UserDataOf(e->qos));
    dds_builtintopic_free_endpoint(e);
  }
  return out;
}

bool WaitForStatus(const Entity& entity, std::uint32_t status, const std::function<bool()>& done,
                   dds_duration_t timeout) {
  if (done()) return true;
  const dds_entity_t participant =
      Check(dds_get_participant(entity.handle()), "dds_get_participant", entity.description());
  // A private waitset on the entity's status condition (enabled for `status` only, so that
  // e.g. DATA_AVAILABLE cannot keep it triggered), plus a shutdown guard.
  struct Local {
    dds_entity_t entity = 0, ws = 0, guard = 0;
    std::uint32_t old_mask = 0;
    bool mask_set = false;
    ~Local() {
      if (guard > 0) ShutdownSignal::Unregister(guard);
      if (guard > 0) (void)dds_delete(guard);
      if (ws > 0) (void)dds_delete(ws);
      if (mask_set) (void)dds_set_status_mask(entity, old_mask);
    }
  } local;
  local.entity = entity.handle();
  Check(dds_get_status_mask(entity.handle(), &local.old_mask), "dds_get_status_mask",
        entity.description());
  Check(dds_set_status_mask(entity.handle(), status), "dds_set_status_mask", entity.description());
  local.mask_set = true;
  local.ws = Check(dds_create_waitset(participant), "dds_create_waitset", entity.description());
  local.guard = Check(dds_create_guardcondition(participant), "dds_create_guardcondition",
                      entity.description());
  Check(dds_waitset_attach(local.ws, entity.handle(), 0), "dds_waitset_attach",
        entity.description());
  Check(dds_waitset_attach(local.ws, local.guard, 1), "dds_waitset_attach", entity.description());
  ShutdownSignal::Register(local.guard);
  const dds_time_t deadline = timeout == DDS_INFINITY ? DDS_NEVER : dds_time() + timeout;
  while (!done()) {
    if (ShutdownSignal::requested() || dds_time() >= deadline) return false;
    Check(dds_waitset_wait_until(local.ws, nullptr, 0, deadline), "dds_waitset_wait_until",
          entity.description());
  }
  return true;
}

}  // namespace detail
}  // namespace saic::dds
