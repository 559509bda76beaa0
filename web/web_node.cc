#include "web_node.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>

namespace saic::web {

namespace sd = saic::dds;

namespace {

std::vector<std::string> AgentPartitions() {
  std::vector<std::string> v;
  for (int i = 1; i <= saic::kMaxAgents; ++i) v.push_back(sd::AgentPartition(i));
  return v;
}

std::string Error(const std::string& message) {
  JsonWriter w;
  w.BeginObject().Key("error").String(message).EndObject();
  return w.Take();
}

// Takes every sample of `reader`; `use` gets the valid ones with their infos.
template <class T, class F>
void TakeAll(sd::Reader<T>& reader, sd::Samples<T>& samples, F&& use) {
  while (reader.Take(samples) > 0)
    for (std::size_t i = 0; i < samples.size(); ++i) use(samples[i], samples.info(i));
}

}  // namespace

WebNode::WebNode(int domain, View& view)
    : domain_(domain),
      view_(view),
      participant_(static_cast<dds_domainid_t>(domain)),
      drops_("saic-web"),
      status_topic_(sd::MakeTopic<msg::ProcessStatus>(participant_)),
      progress_topic_(sd::MakeTopic<msg::Progress>(participant_)),
      result_topic_(sd::MakeTopic<msg::Result>(participant_)),
      stats_topic_(sd::MakeTopic<msg::ChannelStats>(participant_)),
      codebook_topic_(sd::MakeTopic<msg::Codebook>(participant_)),
      settings_topic_(sd::MakeTopic<msg::ChannelSettings>(participant_)),
      agents_(participant_, AgentPartitions()),
      status_(participant_, status_topic_),
      progress_(participant_, progress_topic_, sd::Qos::Monitor()),
      results_(participant_, result_topic_),
      stats_(participant_, stats_topic_),
      codebooks_(agents_, codebook_topic_) {}

void WebNode::Keep(const sd::Verdict& v, std::string_view what, bool& ok) {
  ok = drops_.Keep(v, what);
  if (!ok) view_.OnDrop(v.reason);
}

void WebNode::Run(const std::atomic<bool>& stop) {
  sd::WaitSet waitset(participant_);
  waitset.Attach(status_.condition(), 1);
  waitset.Attach(progress_.condition(), 2);
  waitset.Attach(results_.condition(), 3);
  waitset.Attach(stats_.condition(), 4);
  waitset.Attach(codebooks_.condition(), 5);
  sd::Samples<msg::ProcessStatus> status(32);
  sd::Samples<msg::Progress> progress(16);
  sd::Samples<msg::Result> results(16);
  sd::Samples<msg::ChannelStats> stats(8);
  sd::Samples<msg::Codebook> codebooks(8);
  spdlog::info("saic-web: reading domain {}", domain_);
  while (!stop.load()) {
    const auto now = View::Clock::now();
    bool ok = false;
    TakeAll(status_, status, [&](const msg::ProcessStatus& s, const dds_sample_info_t& info) {
      // A sample with data is checked before its name is read; the key (the name) is set in
      // the samples that only report an instance's state (no writer alive: lost or exited).
      if (info.valid_data) {
        Keep(sd::ValidateProcessStatus(s, {}), "process status", ok);
        if (ok && info.instance_state == DDS_IST_ALIVE) view_.OnStatus(s, now);
        return;
      }
      if (info.instance_state != DDS_IST_ALIVE && strnlen(s.name, sizeof s.name) < sizeof s.name)
        view_.OnStatusGone(s.name, now);
    });
    TakeAll(progress_, progress, [&](const msg::Progress& p, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Keep(sd::ValidateProgress(p, {}), "progress", ok);
      if (ok) view_.OnProgress(p, now);
    });
    TakeAll(results_, results, [&](const msg::Result& r, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Keep(sd::ValidateResult(r, {}), "result", ok);
      if (ok) view_.OnResult(r);
    });
    TakeAll(stats_, stats, [&](const msg::ChannelStats& s, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      Keep(sd::ValidateChannelStats(s, {}), "channel statistics", ok);
      if (ok) view_.OnChannel(s, now);
    });
    TakeAll(codebooks_, codebooks, [&](const msg::Codebook& m, const dds_sample_info_t& info) {
      if (!info.valid_data) return;
      // Any run's, scheme's, width's and grid's codebook (saic-web has no config), of an
      // agent of the team.
      sd::CodebookContext ctx;
      ctx.agent_id = m.agent_id >= 1 && m.agent_id <= saic::kMaxAgents ? m.agent_id : 0;
      Keep(sd::ValidateCodebook(m, ctx), "codebook", ok);
      if (ok) view_.OnCodebook(m);
    });
    for (dds_attach_t t : waitset.Wait(DDS_MSECS(200)))
      if (t == sd::WaitSet::kShutdown) throw sd::Interrupted("interrupted");
  }
}

SetOutcome WebNode::SetChannel(const ChannelRequest& request, std::chrono::milliseconds wait) {
  const auto start = View::Clock::now();
  std::unique_lock lock(set_mutex_, std::defer_lock);
  if (!lock.try_lock_for(wait + std::chrono::milliseconds(500)))
    return {503, Error("busy: another channel request is under way")};
  // The channel publishes its statistics about once a second: 3 s without any is no channel.
  std::vector<int> now_budgets;  // every sender's, as the channel applies them now
  const auto latest = view_.Channel(std::chrono::seconds(3), &now_budgets);
  if (!latest)
    return {503, Error("no channel answers on domain " + std::to_string(domain_) +
                       " (no channel statistics for 3 s)")};
  // "agent": sender I's budget, the others' kept; the settings then name every sender's.
  std::vector<std::uint16_t> senders;
  if (request.agent > 0) {
    if (now_budgets.empty()) return {503, Error("the channel reports no budgets per sender")};
    if (request.agent > static_cast<int>(now_budgets.size()))
      return {400, Error("agent " + std::to_string(request.agent) + ": the run has " +
                         std::to_string(now_budgets.size()) + " agents (1.." +
                         std::to_string(now_budgets.size()) + ")")};
    for (int c : now_budgets) senders.push_back(static_cast<std::uint16_t>(c));
    senders[static_cast<std::size_t>(request.agent - 1)] = static_cast<std::uint16_t>(request.bits);
  }
  sd::Writer<msg::ChannelSettings> writer(participant_, settings_topic_);
  const auto left = [&] {
    return std::max<std::int64_t>(
        0, std::chrono::duration_cast<std::chrono::nanoseconds>(start + wait - View::Clock::now())
               .count());
  };
  if (!writer.WaitForReaders(1, left()))
    return {503, Error("no channel reads channel settings on domain " + std::to_string(domain_))};
  msg::ChannelSettings set{};
  set.run_id = latest->run_id;
  set.version = latest->settings_version + 1;
  set.budget = static_cast<std::uint16_t>(request.bits);
  if (!senders.empty()) {
    set.budget = *std::min_element(senders.begin(), senders.end());
    if (std::all_of(senders.begin(), senders.end(), [&](auto c) { return c == senders[0]; }))
      senders.clear();  // one budget for every sender again
    sd::Borrow(set.sender_budgets, senders);
  }
  set.erasure = request.erasure;
  set.flip = request.flip;
  set.request_id = sd::NewRequestId();
  writer.Write(set);
  (void)writer.WaitForAcks(left());
  const auto applied = view_.AwaitApplied(set.request_id, set.version, start, start + wait);
  char request_hex[24];
  std::snprintf(request_hex, sizeof request_hex, "%" PRIx64, set.request_id);
  if (!applied) {
    spdlog::warn("saic-web: channel settings version {} (request {}) not applied within {} ms",
                 set.version, request_hex, wait.count());
    return {503, Error("the channel did not apply version " + std::to_string(set.version) +
                       " within " + std::to_string(wait.count()) + " ms (is a phase running?)")};
  }
  if (applied->request_id != set.request_id) {
    spdlog::warn("saic-web: version {} went to another setter's request; {} was dropped",
                 applied->version, request_hex);
    return {409, Error("version " + std::to_string(applied->version) +
                       " went to another setter's change (budget " +
                       std::to_string(applied->budget) + " bits); this one was dropped")};
  }
  spdlog::info(
      "saic-web: channel settings version {} (request {}) applied from tick {}: "
      "budget {} bits, erasure {}, flip {}",
      applied->version, request_hex, applied->from_tick, applied->budget, applied->erasure,
      applied->flip);
  JsonWriter w;
  w.BeginObject().Key("version").Uint(applied->version).Key("from_tick").Uint(applied->from_tick);
  w.Key("budget").Int(applied->budget).Key("sender_budgets").BeginArray();
  for (int c : applied->sender_budgets) w.Int(c);
  w.EndArray();
  w.Key("erasure").Number(applied->erasure);
  w.Key("flip").Number(applied->flip).Key("request").String(request_hex).EndObject();
  return {200, w.Take()};
}

}  // namespace saic::web
