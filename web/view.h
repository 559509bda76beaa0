// What saic-web shows, kept from the samples it reads: every process's
// status and whether it is alive, the environment's progress over time with the moving average
// of the return, the marks on that time line (phase boundaries, rate changes, agents switching
// width), the channel's settings and statistics, every agent's codebooks and the coordinator's
// results. Every sample comes here validated (web_node.cc). The view answers GET /api/state as
// one JSON document and numbers every change as an event for GET /api/events (Server-Sent
// Events): an event stream starts with the state and then follows the events in order.
// Thread-safe: the DDS thread writes, the HTTP threads read.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "saic/dds/types.h"
#include "saic/dds/validate.h"

namespace saic::web {

namespace msg = saic::msg;

struct ViewLimits {
  std::size_t points = 7200;  // progress points kept (30 min at 4 per second)
  std::size_t marks = 1000;
  std::size_t events = 512;  // events kept for streams that fall behind
  int average_windows = 20;  // the moving average of the return: the last 20 windows (~5 s)
};

// The channel's acknowledgement of one request (ChannelStats.settings_request_id).
struct Applied {
  std::uint64_t request_id = 0;
  std::uint32_t version = 0;
  std::uint64_t from_tick = 0;
  int budget = 0;
  std::vector<int> sender_budgets;  // every sender's (ChannelStats.sender_budgets)
  double erasure = 0, flip = 0;
  std::chrono::steady_clock::time_point seen{};  // when saic-web learnt of it
};

class View {
 public:
  using Clock = std::chrono::steady_clock;
  struct Event {
    std::uint64_t seq = 0;
    std::string type;  // process, progress, mark, channel, codebook, result, web
    std::string data;  // JSON, one line
  };

  explicit View(ViewLimits limits = {}, Clock::time_point start = Clock::now());

  // --- the DDS thread ---
  void OnStatus(const msg::ProcessStatus& s, Clock::time_point now);
  // The status instance of `name` has no live writer any more (lease expired, exited).
  void OnStatusGone(const std::string& name, Clock::time_point now);
  void OnProgress(const msg::Progress& p, Clock::time_point now);
  void OnChannel(const msg::ChannelStats& s, Clock::time_point now);
  void OnCodebook(const msg::Codebook& m);
  void OnResult(const msg::Result& r);
  void OnDrop(saic::dds::Reason r);
  // saic-web's own figures (the web member of the state): streams open, refused, requests.
  void SetWebCounters(int streams, int max_streams, std::uint64_t streams_refused,
                      bool token_required);

  // --- the HTTP threads ---
  // (`seq`, if given, gets the state's seq: the events after it are those it does not hold)
  std::string StateJson(std::uint64_t* seq = nullptr) const;
  std::uint64_t seq() const;
  // The events after `seq`, waiting up to `wait` for one (empty: none came); nullopt when
  // some after `seq` are no longer kept (the stream starts again from the state).
  std::optional<std::vector<Event>> EventsAfter(std::uint64_t seq, Clock::duration wait,
                                                const std::atomic<bool>& stop) const;
  // Wakes every EventsAfter (the server stops).
  void WakeAll() const;
  // The channel's latest statistics if they are at most `max_age` old.
  // (its sender_budgets are not kept: they come in `sender_budgets`, one per agent of the run)
  std::optional<msg::ChannelStats> Channel(Clock::duration max_age,
                                           std::vector<int>* sender_budgets = nullptr) const;
  // Waits until the channel acknowledges `request_id` or applies a version >= `version` by
  // another request (returned too: the caller's was dropped), of the changes seen from `since`
  // on (the request's start: not an earlier channel's versions); nullopt after `deadline`.
  std::optional<Applied> AwaitApplied(std::uint64_t request_id, std::uint32_t version,
                                      Clock::time_point since, Clock::time_point deadline) const;

 private:
  struct ProcessRow {
    msg::ProcessStatus status{};
    bool alive = true;
    int restarts = 0;
    Clock::time_point seen{};
  };
  struct Point {
    double t = 0;
    msg::Progress p{};
    std::optional<double> average;  // moving average of the return
  };
  double Seconds(Clock::time_point now) const;
  void Emit(std::string type, std::string data);  // under mutex_
  void Mark(std::string json);                    // under mutex_
  std::string ProcessJson(const std::string& name, const ProcessRow& row) const;
  std::string PointJson(const Point& p) const;
  std::string ChannelJson() const;
  std::string WebJson() const;
  static std::string CodebookJson(const msg::Codebook& m, const std::vector<std::uint16_t>& codes);
  static std::string ResultJson(const msg::Result& r);

  ViewLimits limits_;
  Clock::time_point start_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::uint64_t seq_ = 0;
  std::deque<Event> events_;
  std::map<std::string, ProcessRow> processes_;
  std::deque<Point> points_;
  std::deque<std::string> marks_;             // JSON objects
  std::optional<msg::ChannelStats> channel_;  // (its sender_budgets: channel_senders_)
  std::vector<int> channel_senders_;
  Clock::time_point channel_seen_{};
  std::deque<Applied> applied_;  // the latest settings changes the channel reported
  struct CodebookEntry {
    msg::Codebook m{};
    std::vector<std::uint16_t> codes;
  };
  std::map<std::tuple<std::uint64_t, int, int, int>, CodebookEntry> codebooks_;
  std::map<std::tuple<std::uint64_t, int, int>, msg::Result> results_;
  std::array<std::uint64_t, saic::dds::kNumReasons> drops_{};
  int streams_ = 0, max_streams_ = 0;
  std::uint64_t streams_refused_ = 0;
  bool token_required_ = false;
};

}  // namespace saic::web
