#include "view.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <utility>

#include "json.h"
#include "saic/dds/node.h"
#include "saic/dds/processes.h"
#include "saic/dds/sequence.h"

namespace saic::web {

using saic::dds::Reason;

namespace {

std::string Hex(std::uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%" PRIx64, v);
  return buf;
}
std::string Scheme(msg::Scheme s) { return saic::SchemeName(saic::dds::FromWire(s)); }

}  // namespace

View::View(ViewLimits limits, Clock::time_point start) : limits_(limits), start_(start) {}

double View::Seconds(Clock::time_point now) const {
  return std::chrono::duration<double>(now - start_).count();
}

void View::Emit(std::string type, std::string data) {
  Event e;
  e.seq = ++seq_;
  e.type = std::move(type);
  e.data = std::move(data);
  events_.push_back(std::move(e));
  while (events_.size() > limits_.events) events_.pop_front();
  changed_.notify_all();
}

void View::Mark(std::string json) {
  marks_.push_back(json);
  while (marks_.size() > limits_.marks) marks_.pop_front();
  Emit("mark", std::move(json));
}

void View::OnStatus(const msg::ProcessStatus& s, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  const std::string name = s.name;
  auto [it, fresh] = processes_.try_emplace(name);
  ProcessRow& row = it->second;
  if (!fresh && row.status.incarnation != s.incarnation) {
    ++row.restarts;
    JsonWriter w;
    w.BeginObject().Key("type").String("restart").Key("t").Number(Seconds(now));
    w.Key("process").String(name).EndObject();
    Mark(w.Take());
  }
  // An agent that switches width (its codes' B): the agents following a rate change.
  if (!fresh && s.role == saic_msg_ROLE_AGENT && row.status.bits != s.bits &&
      row.status.incarnation == s.incarnation) {
    JsonWriter w;
    w.BeginObject().Key("type").String("width").Key("t").Number(Seconds(now));
    w.Key("process").String(name).Key("agent").Int(s.agent_id).Key("bits").Int(s.bits);
    w.Key("was").Int(row.status.bits).EndObject();
    Mark(w.Take());
  }
  row.status = s;
  row.alive = true;
  row.seen = now;
  Emit("process", ProcessJson(name, row));
}

void View::OnStatusGone(const std::string& name, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto it = processes_.find(name);
  if (it == processes_.end() || !it->second.alive) return;
  it->second.alive = false;
  it->second.seen = now;
  JsonWriter w;
  w.BeginObject().Key("type").String("lost").Key("t").Number(Seconds(now));
  w.Key("process").String(name).Key("state").String(saic::dds::StateName(it->second.status.state));
  w.EndObject();
  Mark(w.Take());
  Emit("process", ProcessJson(name, it->second));
}

void View::OnProgress(const msg::Progress& p, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (points_.empty() || points_.back().p.phase_index != p.phase_index ||
      points_.back().p.run_id != p.run_id) {
    JsonWriter w;
    w.BeginObject().Key("type").String("phase").Key("t").Number(Seconds(now));
    w.Key("run").Uint(p.run_id).Key("phase").Uint(p.phase_index);
    w.Key("kind").String(saic::dds::PhaseKindName(p.kind)).Key("scheme").String(Scheme(p.scheme));
    w.Key("bits").Int(p.bits).EndObject();
    Mark(w.Take());
  }
  Point pt;
  pt.t = Seconds(now);
  pt.p = p;
  // The moving average: the returns of the episodes that ended in this window and the
  // previous ones of the phase, up to average_windows windows.
  double sum = p.window_mean_return * p.window_episodes;
  double n = p.window_episodes;
  int k = 1;
  for (auto it = points_.rbegin(); it != points_.rend() && k < limits_.average_windows; ++it, ++k) {
    if (it->p.phase_index != p.phase_index || it->p.run_id != p.run_id) break;
    sum += it->p.window_mean_return * it->p.window_episodes;
    n += it->p.window_episodes;
  }
  if (n > 0) pt.average = sum / n;
  points_.push_back(pt);
  while (points_.size() > limits_.points) points_.pop_front();
  Emit("progress", PointJson(pt));
}

void View::OnChannel(const msg::ChannelStats& s, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  const bool changed = !channel_ || channel_->settings_version != s.settings_version ||
                       channel_->settings_request_id != s.settings_request_id ||
                       channel_->run_id != s.run_id;
  channel_ = s;
  const auto senders = saic::dds::View(s.sender_budgets);  // (the sample's buffer: copied)
  channel_senders_.assign(senders.begin(), senders.end());
  channel_->sender_budgets = {};
  channel_seen_ = now;
  if (changed && s.settings_version > 0) {
    Applied a;
    a.request_id = s.settings_request_id;
    a.version = s.settings_version;
    a.from_tick = s.settings_tick;
    a.budget = s.budget;
    a.sender_budgets = channel_senders_;
    a.erasure = s.erasure;
    a.flip = s.flip;
    a.seen = now;
    applied_.push_back(a);
    while (applied_.size() > 64) applied_.pop_front();
    JsonWriter w;
    w.BeginObject().Key("type").String("rate").Key("t").Number(Seconds(now));
    w.Key("version").Uint(s.settings_version).Key("from_tick").Uint(s.settings_tick);
    w.Key("phase").Uint(s.phase_index).Key("budget").Int(s.budget);
    w.Key("sender_budgets").BeginArray();
    for (int c : channel_senders_) w.Int(c);
    w.EndArray();
    w.Key("erasure").Number(s.erasure).Key("flip").Number(s.flip);
    w.Key("request").String(Hex(s.settings_request_id)).EndObject();
    Mark(w.Take());
  }
  Emit("channel", ChannelJson());
}

void View::OnCodebook(const msg::Codebook& m) {
  std::lock_guard lock(mutex_);
  CodebookEntry e;
  e.m = m;
  e.m.codes = {};  // the copy keeps no pointer into the reader's buffers
  const auto codes = saic::dds::View(m.codes);
  e.codes.assign(codes.begin(), codes.end());
  const auto key = std::tuple{m.run_id, static_cast<int>(m.agent_id), static_cast<int>(m.scheme),
                              static_cast<int>(m.bits)};
  Emit("codebook", CodebookJson(e.m, e.codes));
  codebooks_[key] = std::move(e);
}

void View::OnResult(const msg::Result& r) {
  std::lock_guard lock(mutex_);
  results_[{r.run_id, static_cast<int>(r.scheme), r.bits}] = r;
  Emit("result", ResultJson(r));
}

void View::OnDrop(Reason r) {
  std::lock_guard lock(mutex_);
  ++drops_[static_cast<std::size_t>(r)];
  Emit("web", WebJson());
}

void View::SetWebCounters(int streams, int max_streams, std::uint64_t streams_refused,
                          bool token_required) {
  std::lock_guard lock(mutex_);
  streams_ = streams;
  max_streams_ = max_streams;
  streams_refused_ = streams_refused;
  token_required_ = token_required;
  Emit("web", WebJson());
}

std::string View::ProcessJson(const std::string& name, const ProcessRow& row) const {
  const msg::ProcessStatus& s = row.status;
  JsonWriter w;
  w.BeginObject().Key("name").String(name).Key("role").String(saic::dds::RoleName(s.role));
  w.Key("agent").Int(s.agent_id).Key("pid").Uint(s.pid).Key("run").Uint(s.run_id);
  w.Key("state").String(saic::dds::StateName(s.state)).Key("phase").Uint(s.phase_index);
  w.Key("kind").String(saic::dds::PhaseKindName(s.kind)).Key("episode").Uint(s.episode);
  w.Key("ticks_per_s").Number(s.ticks_per_s);
  // Every process steps all of the phase's lanes at each tick (lockstep): its lane-steps/s is
  // its ticks/s times the lanes per tick of the environment's newest progress of that phase.
  w.Key("lane_steps_per_s");
  if (!points_.empty() && points_.back().p.run_id == s.run_id &&
      points_.back().p.phase_index == s.phase_index && points_.back().p.tick > 0 &&
      s.state == saic_msg_STATE_RUNNING)
    w.Number(s.ticks_per_s * static_cast<double>(points_.back().p.lane_steps) /
             static_cast<double>(points_.back().p.tick));
  else
    w.Null();
  w.Key("checkpoint");
  if (s.has_checkpoint)
    w.Uint(s.checkpoint_tick);
  else
    w.Null();
  w.Key("bits");
  if (s.role == saic_msg_ROLE_AGENT)
    w.Int(s.bits);
  else
    w.Null();
  w.Key("drops").BeginObject();
  for (int r = 1; r < saic::dds::kNumReasons; ++r)
    if (s.drops[r] > 0) w.Key(saic::dds::ReasonName(static_cast<Reason>(r))).Uint(s.drops[r]);
  w.EndObject();
  w.Key("detail").String(s.detail).Key("incarnation").String(Hex(s.incarnation));
  w.Key("alive").Bool(row.alive).Key("restarts").Int(row.restarts);
  w.Key("seen_t").Number(Seconds(row.seen)).EndObject();
  return w.Take();
}

std::string View::PointJson(const Point& pt) const {
  const msg::Progress& p = pt.p;
  JsonWriter w;
  w.BeginObject().Key("t").Number(pt.t).Key("run").Uint(p.run_id).Key("phase").Uint(p.phase_index);
  w.Key("kind").String(saic::dds::PhaseKindName(p.kind)).Key("scheme").String(Scheme(p.scheme));
  w.Key("bits").Int(p.bits).Key("episodes").Uint(p.episodes);
  w.Key("episodes_done").Uint(p.episodes_done).Key("tick").Uint(p.tick);
  w.Key("lane_steps").Uint(p.lane_steps).Key("window_s").Number(p.window_s);
  w.Key("window_episodes").Uint(p.window_episodes);
  w.Key("window_mean_return").Number(p.window_mean_return);
  w.Key("lane_steps_per_s").Number(p.lane_steps_per_s).Key("return_average");
  if (pt.average)
    w.Number(*pt.average);
  else
    w.Null();
  w.EndObject();
  return w.Take();
}

std::string View::ChannelJson() const {
  if (!channel_) return "null";
  const msg::ChannelStats& s = *channel_;
  JsonWriter w;
  w.BeginObject().Key("run").Uint(s.run_id).Key("phase").Uint(s.phase_index);
  w.Key("tick").Uint(s.tick).Key("settings_version").Uint(s.settings_version);
  w.Key("settings_tick").Uint(s.settings_tick);
  w.Key("settings_request").String(Hex(s.settings_request_id));
  w.Key("budget").Int(s.budget).Key("erasure").Number(s.erasure).Key("flip").Number(s.flip);
  w.Key("sender_budgets").BeginArray();  // agent i's at i - 1, one per agent of the run
  for (int c : channel_senders_) w.Int(c);
  w.EndArray();
  w.Key("messages").Uint(s.messages).Key("bits").Uint(s.bits);
  w.Key("truncated").Uint(s.truncated).Key("erased").Uint(s.erased);
  w.Key("flipped_bits").Uint(s.flipped_bits);
  w.Key("messages_per_s").Number(s.messages_per_s).Key("bits_per_s").Number(s.bits_per_s);
  w.Key("truncated_per_s").Number(s.truncated_per_s).Key("erased_per_s").Number(s.erased_per_s);
  w.Key("flipped_bits_per_s").Number(s.flipped_bits_per_s);
  w.Key("seen_t").Number(Seconds(channel_seen_)).EndObject();
  return w.Take();
}

std::string View::WebJson() const {
  JsonWriter w;
  w.BeginObject().Key("streams").Int(streams_).Key("max_streams").Int(max_streams_);
  w.Key("streams_refused").Uint(streams_refused_).Key("token_required").Bool(token_required_);
  w.Key("drops").BeginObject();
  for (int r = 1; r < saic::dds::kNumReasons; ++r)
    if (drops_[static_cast<std::size_t>(r)] > 0)
      w.Key(saic::dds::ReasonName(static_cast<Reason>(r)))
          .Uint(drops_[static_cast<std::size_t>(r)]);
  w.EndObject().EndObject();
  return w.Take();
}

std::string View::CodebookJson(const msg::Codebook& m, const std::vector<std::uint16_t>& codes) {
  JsonWriter w;
  w.BeginObject().Key("run").Uint(m.run_id).Key("agent").Int(m.agent_id);
  w.Key("scheme").String(Scheme(m.scheme)).Key("bits").Int(m.bits);
  w.Key("version").Uint(m.version).Key("grid").Int(m.grid).Key("goal").Int(m.goal);
  w.Key("codes").BeginArray();
  for (auto c : codes) w.Int(c);
  w.EndArray().EndObject();
  return w.Take();
}

std::string View::ResultJson(const msg::Result& r) {
  JsonWriter w;
  w.BeginObject().Key("run").Uint(r.run_id).Key("scheme").String(Scheme(r.scheme));
  w.Key("bits").Int(r.bits).Key("objective").Number(r.objective);
  w.Key("optimum").Number(r.optimum).Key("normalized").Number(r.normalized);
  w.Key("is_run_result").Bool(r.is_run_result).EndObject();
  return w.Take();
}

std::string View::StateJson(std::uint64_t* seq) const {
  std::lock_guard lock(mutex_);
  if (seq != nullptr) *seq = seq_;
  JsonWriter w;
  w.BeginObject().Key("seq").Uint(seq_).Key("t").Number(Seconds(Clock::now()));
  w.Key("web").Raw(WebJson());
  // The run's processes in the table's order (saic/dds/processes.h, a team of any size), then
  // any other.
  w.Key("processes").BeginArray();
  std::vector<std::string> order;
  for (const auto& id : saic::dds::RunProcesses(saic::kMaxAgents))
    if (processes_.count(id.name)) order.push_back(id.name);
  for (const auto& [name, row] : processes_)
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  for (const auto& name : order) w.Raw(ProcessJson(name, processes_.at(name)));
  w.EndArray();
  w.Key("progress").BeginArray();
  for (const Point& p : points_) w.Raw(PointJson(p));
  w.EndArray();
  w.Key("marks").BeginArray();
  for (const auto& m : marks_) w.Raw(m);
  w.EndArray();
  w.Key("channel").Raw(ChannelJson());
  w.Key("codebooks").BeginArray();
  for (const auto& [key, e] : codebooks_) w.Raw(CodebookJson(e.m, e.codes));
  w.EndArray();
  w.Key("results").BeginArray();
  for (const auto& [key, r] : results_) w.Raw(ResultJson(r));
  w.EndArray().EndObject();
  return w.Take();
}

std::uint64_t View::seq() const {
  std::lock_guard lock(mutex_);
  return seq_;
}

std::optional<std::vector<View::Event>> View::EventsAfter(std::uint64_t seq, Clock::duration wait,
                                                          const std::atomic<bool>& stop) const {
  std::unique_lock lock(mutex_);
  changed_.wait_for(lock, wait, [&] { return seq_ > seq || stop.load(); });
  std::vector<Event> out;
  if (seq_ <= seq) return out;
  if (events_.empty() || events_.front().seq > seq + 1) return std::nullopt;
  for (const Event& e : events_)
    if (e.seq > seq) out.push_back(e);
  return out;
}

void View::WakeAll() const {
  std::lock_guard lock(mutex_);
  changed_.notify_all();
}

std::optional<msg::ChannelStats> View::Channel(Clock::duration max_age,
                                               std::vector<int>* sender_budgets) const {
  std::lock_guard lock(mutex_);
  if (!channel_ || Clock::now() - channel_seen_ > max_age) return std::nullopt;
  if (sender_budgets != nullptr) *sender_budgets = channel_senders_;
  return channel_;
}

std::optional<Applied> View::AwaitApplied(std::uint64_t request_id, std::uint32_t version,
                                          Clock::time_point since,
                                          Clock::time_point deadline) const {
  std::unique_lock lock(mutex_);
  std::optional<Applied> found;
  changed_.wait_until(lock, deadline, [&] {
    for (const Applied& a : applied_)
      if (a.request_id == request_id) return found = a, true;
    for (const Applied& a : applied_)
      if (a.seen >= since && a.version >= version) return found = a, true;
    return false;
  });
  return found;
}

}  // namespace saic::web
