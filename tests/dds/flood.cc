#include "flood.h"

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "saic/dds/dds.h"
#include "saic/dds/sequence.h"
#include "saic/dds/topics.h"
#include "saic/dds/types.h"

namespace saic::test {
namespace {

namespace sd = saic::dds;
namespace msg = saic::msg;

// One topic in one partition: a best-effort (per-step) or late-joining reader of what the run
// sends, and a writer with the topic's own recipe, so that it matches the run's readers.
template <class T>
class Tap {
 public:
  Tap(sd::Participant& participant, const std::string& partition, const sd::Qos& ear)
      : topic_(sd::MakeTopic<T>(participant)),
        subscriber_(participant, partition.empty() ? std::vector<std::string>{}
                                                   : std::vector<std::string>{partition}),
        publisher_(participant, partition.empty() ? std::vector<std::string>{}
                                                  : std::vector<std::string>{partition}),
        reader_(subscriber_, topic_, ear),
        writer_(publisher_, topic_),
        samples_(16) {}

  // Takes what arrived and hands the newest valid sample of each batch to `keep`, which must
  // copy what it keeps before it returns (the next take reuses the buffers).
  template <class F>
  void Hear(F&& keep) {
    while (reader_.Take(samples_) > 0) {
      const T* newest = nullptr;
      for (std::size_t i = 0; i < samples_.size(); ++i)
        if (samples_.valid(i)) newest = &samples_[i];
      if (newest != nullptr) keep(*newest);
    }
  }
  void Write(const T& sample) {
    try {
      writer_.Write(sample);
      ++written_;
    } catch (const sd::Error&) {
      ++refused_;  // the serializer refused it (a bound): still a malformed sample tried
    }
  }
  std::uint64_t written() const { return written_; }
  std::uint64_t refused() const { return refused_; }
  std::uint32_t matched() const { return writer_.matched_readers(); }

 private:
  sd::Topic<T> topic_;
  sd::Subscriber subscriber_;
  sd::Publisher publisher_;
  sd::Reader<T> reader_;
  sd::Writer<T> writer_;
  sd::Samples<T> samples_;
  std::uint64_t written_ = 0, refused_ = 0;
};

template <class Seq>
std::vector<sd::SequenceElement<Seq>> Copy(const Seq& s) {
  const auto v = sd::View(s);
  return {v.begin(), v.end()};
}

std::uint64_t Incarnation(std::uint64_t k) { return 0x5eed000000000000ULL + k; }

}  // namespace

int RunFlood(int domain, int agents, double seconds) {
  sd::Participant participant(domain);
  const sd::Qos step = sd::Qos::Monitor(1);     // hears the per-step traffic, never slows it
  const sd::Qos late = sd::Qos::LateJoiner(1);  // and the latest of every control instance
  const sd::Qos status = sd::Qos::Status();
  std::vector<std::unique_ptr<Tap<msg::ObservationBatch>>> obs;
  std::vector<std::unique_ptr<Tap<msg::CodeBatch>>> codes;
  std::vector<std::unique_ptr<Tap<msg::DeliveredBatch>>> delivered;
  std::vector<std::unique_ptr<Tap<msg::ActionBatch>>> actions;
  std::vector<std::unique_ptr<Tap<msg::Codebook>>> codebooks;
  std::vector<std::unique_ptr<Tap<msg::QTable>>> qtables;
  for (int a = 1; a <= agents; ++a) {
    const std::string p = sd::AgentPartition(a);
    obs.push_back(std::make_unique<Tap<msg::ObservationBatch>>(participant, p, step));
    codes.push_back(std::make_unique<Tap<msg::CodeBatch>>(participant, p, step));
    delivered.push_back(std::make_unique<Tap<msg::DeliveredBatch>>(participant, p, step));
    actions.push_back(std::make_unique<Tap<msg::ActionBatch>>(participant, p, step));
    codebooks.push_back(std::make_unique<Tap<msg::Codebook>>(participant, p, late));
    qtables.push_back(std::make_unique<Tap<msg::QTable>>(participant, p, late));
  }
  Tap<msg::StepResultBatch> results(participant, "", step);
  Tap<msg::PhaseControl> controls(participant, "", late);
  Tap<msg::ChannelSettings> settings(participant, "", late);
  Tap<msg::ChannelStats> stats(participant, "", late);
  Tap<msg::ProcessStatus> statuses(participant, "", status);
  Tap<msg::PhaseSummary> summaries(participant, "", late);
  Tap<msg::Progress> progress(participant, "", step);
  Tap<msg::Result> evaluated(participant, "", late);

  // What was heard last of each (the run's own keys and values).
  std::uint64_t run = 0;
  std::map<int, msg::ObservationBatch> obs_heard;
  std::map<int, std::vector<msg::ObservationLane>> obs_lanes;
  std::map<int, msg::CodeBatch> code_heard;
  std::map<int, std::vector<msg::CodeLane>> code_lanes;
  std::map<int, msg::DeliveredBatch> delivered_heard;
  std::map<int, std::vector<std::uint16_t>> delivered_budgets;
  std::map<int, std::vector<msg::DeliveredLane>> delivered_lanes;
  std::map<int, msg::ActionBatch> action_heard;
  std::map<int, std::vector<msg::ActionLane>> action_lanes;
  std::map<int, msg::Codebook> codebook_heard;
  std::map<int, std::vector<std::uint16_t>> codebook_codes;
  std::map<int, msg::QTable> qtable_heard;
  std::map<int, std::vector<double>> qtable_q, qtable_visits;
  std::optional<msg::StepResultBatch> result_heard;
  std::vector<msg::StepResultLane> result_lanes;
  std::optional<msg::PhaseControl> control_heard;
  std::optional<msg::ChannelStats> stats_heard;
  std::vector<std::uint16_t> stats_budgets;
  std::map<std::string, msg::ProcessStatus> status_heard;
  std::optional<msg::PhaseSummary> summary_heard;
  std::vector<double> summary_visits;
  std::optional<msg::Progress> progress_heard;
  std::optional<msg::Result> result_value_heard;

  sd::WaitSet waitset(participant);
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(seconds);
  std::uint64_t forged = 0, malformed = 0;
  for (std::uint64_t k = 0; !waitset.shutdown() && std::chrono::steady_clock::now() < deadline;
       ++k) {
    const bool bad = k % 4 == 3;  // every fourth round is out of every range
    controls.Hear([&](const auto& h) { control_heard = h, run = h.run_id; });
    for (int a = 1; a <= agents; ++a) {
      const auto i = static_cast<std::size_t>(a - 1);
      obs[i]->Hear(
          [&](const auto& h) { obs_heard[a] = h, obs_lanes[a] = Copy(h.lanes), run = h.run_id; });
      codes[i]->Hear([&](const auto& h) { code_heard[a] = h, code_lanes[a] = Copy(h.lanes); });
      delivered[i]->Hear([&](const auto& h) {
        delivered_heard[a] = h, delivered_lanes[a] = Copy(h.lanes);
        delivered_budgets[a] = Copy(h.sender_budgets);
      });
      actions[i]->Hear(
          [&](const auto& h) { action_heard[a] = h, action_lanes[a] = Copy(h.lanes); });
      codebooks[i]->Hear(
          [&](const auto& h) { codebook_heard[a] = h, codebook_codes[a] = Copy(h.codes); });
      qtables[i]->Hear([&](const auto& h) {
        qtable_heard[a] = h, qtable_q[a] = Copy(h.q), qtable_visits[a] = Copy(h.visits);
      });

      if (obs_heard.count(a)) {
        msg::ObservationBatch b = obs_heard[a];
        auto lanes = obs_lanes[a];
        for (auto& l : lanes)
          l.cell = bad ? 9999 : static_cast<std::uint16_t>(l.cell == 1 ? 2 : l.cell - 1);
        sd::Borrow(b.lanes, lanes);
        obs[i]->Write(b);
      }
      if (code_heard.count(a)) {
        msg::CodeBatch b = code_heard[a];
        auto lanes = code_lanes[a];
        for (auto& l : lanes)
          l.code = bad ? 999 : static_cast<std::uint16_t>(l.bits > 0 ? l.code ^ 1 : 0);
        sd::Borrow(b.lanes, lanes);
        codes[i]->Write(b);
      }
      if (delivered_heard.count(a)) {
        msg::DeliveredBatch b = delivered_heard[a];
        sd::Borrow(b.sender_budgets, delivered_budgets[a]);
        auto lanes = delivered_lanes[a];
        for (auto& l : lanes)
          if (!l.erased)
            l.code = bad ? 999 : static_cast<std::uint16_t>(l.bits > 0 ? l.code ^ 1 : 0);
        if (bad) b.budget = 99;
        sd::Borrow(b.lanes, lanes);
        delivered[i]->Write(b);
      }
      if (action_heard.count(a)) {
        msg::ActionBatch b = action_heard[a];
        auto lanes = action_lanes[a];
        for (auto& l : lanes) l.action = static_cast<std::uint8_t>(bad ? 9 : (l.action + 1) % 5);
        sd::Borrow(b.lanes, lanes);
        actions[i]->Write(b);
      }
      if (codebook_heard.count(a)) {
        msg::Codebook b = codebook_heard[a];
        auto c = codebook_codes[a];
        for (auto& x : c) x = bad ? 999 : static_cast<std::uint16_t>(b.bits > 0 ? x ^ 1 : 0);
        b.version += 1000 + static_cast<std::uint32_t>(k % 1000);
        sd::Borrow(b.codes, c);
        codebooks[i]->Write(b);
      }
      if (!qtable_heard.count(a) && control_heard && codebook_heard.count(a)) {
        // None heard yet (they come at a phase's end): one of the shape the coordinator expects
        // of this phase, from its control and the agent's codebook.
        msg::QTable t{};
        t.run_id = control_heard->run_id, t.phase_index = control_heard->phase_index;
        t.agent_id = static_cast<std::uint16_t>(a), t.scheme = control_heard->scheme;
        t.bits = control_heard->bits, t.num_actions = 5;
        t.received_codes = static_cast<std::uint16_t>(1u << control_heard->bits);
        t.num_states = static_cast<std::uint32_t>(codebook_codes[a].size()) * t.received_codes;
        qtable_heard[a] = t;
        qtable_q[a].assign(std::size_t{t.num_states} * t.num_actions, 1.0);
        qtable_visits[a].assign(std::size_t{t.num_states} * t.num_actions, 1.0);
      }
      if (qtable_heard.count(a)) {
        msg::QTable b = qtable_heard[a];
        auto q = qtable_q[a], v = qtable_visits[a];
        for (auto& x : q) x = bad ? std::numeric_limits<double>::quiet_NaN() : x + 1.0;
        if (bad) q.push_back(0.0);  // the wrong length
        sd::Borrow(b.q, q);
        sd::Borrow(b.visits, v);
        qtables[i]->Write(b);
      }
    }
    results.Hear([&](const auto& h) { result_heard = h, result_lanes = Copy(h.lanes); });
    settings.Hear([](const auto&) {});
    stats.Hear([&](const auto& h) { stats_heard = h, stats_budgets = Copy(h.sender_budgets); });
    statuses.Hear([&](const auto& h) {
      const std::string name(h.name, strnlen(h.name, sizeof h.name));
      status_heard[name] = h;
    });
    summaries.Hear([&](const auto& h) { summary_heard = h, summary_visits = Copy(h.visits); });
    progress.Hear([&](const auto& h) { progress_heard = h; });
    evaluated.Hear([&](const auto& h) { result_value_heard = h; });

    if (!result_heard && control_heard) {
      // None heard yet (the environment writes one at a phase's end): the end of this phase.
      msg::StepResultBatch b{};
      b.run_id = control_heard->run_id, b.phase_index = control_heard->phase_index;
      b.episodes_finished = control_heard->episodes;
      result_heard = b;
      result_lanes.assign(1, msg::StepResultLane{});
      result_lanes[0].reward = 10.0, result_lanes[0].episode_return = 10.0;
      result_lanes[0].terminated = true, result_lanes[0].done = true;
    }
    if (result_heard) {
      msg::StepResultBatch b = *result_heard;
      auto lanes = result_lanes;
      for (auto& l : lanes) {
        l.reward = bad ? std::numeric_limits<double>::infinity() : l.reward + 1.0;
        l.done = !l.done;
      }
      b.episodes_finished += 1;
      sd::Borrow(b.lanes, lanes);
      results.Write(b);
    }
    if (control_heard) {
      msg::PhaseControl c = *control_heard;
      c.phase_index += 1 + static_cast<std::uint32_t>(k % 8);  // a phase that comes "next"
      c.kind = saic_msg_PHASE_DONE;
      if (bad) c.lanes = 0;
      controls.Write(c);
    }
    {
      msg::ChannelSettings c{};
      c.run_id = run + 1;  // another run's: the operator's door stays shut to this run only
      c.version = 1000000 + static_cast<std::uint32_t>(k);
      c.budget = bad ? 99 : 1;
      c.request_id = k + 1;
      settings.Write(c);
    }
    if (stats_heard) {
      msg::ChannelStats c = *stats_heard;
      sd::Borrow(c.sender_budgets, stats_budgets);
      c.budget = bad ? 999 : 0;
      c.settings_version += 1000;
      stats.Write(c);
    }
    for (auto& [name, st] : status_heard) {
      msg::ProcessStatus s = st;
      s.incarnation = Incarnation(k);  // "restarted"
      s.pid = static_cast<std::uint32_t>(::getpid());
      s.state = k % 2 ? saic_msg_STATE_FAILED : saic_msg_STATE_RUNNING;
      s.control_index += 1000;
      statuses.Write(s);
    }
    if (summary_heard) {
      msg::PhaseSummary s = *summary_heard;
      auto v = summary_visits;
      for (auto& x : v) x += 1.0;
      if (bad) s.agents = 99;
      sd::Borrow(s.visits, v);
      summaries.Write(s);
    }
    if (progress_heard) {
      msg::Progress p = *progress_heard;
      p.episodes_done = bad ? ~std::uint64_t{0} : p.episodes_done + 1;
      progress.Write(p);
    }
    if (result_value_heard) {
      msg::Result r = *result_value_heard;
      r.objective = bad ? -1.0 : 0.0;
      r.normalized = 0.0;
      evaluated.Write(r);
    }
    (bad ? malformed : forged) += 1;
    if (run == 0) waitset.Wait(DDS_MSECS(5));  // nothing heard yet: listen a little first
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::uint64_t total = 0;
  auto line = [&](const char* what, auto& tap) {
    std::printf("flood: %-18s %10llu written, %llu refused by the serializer, %u readers\n", what,
                static_cast<unsigned long long>(tap.written()),
                static_cast<unsigned long long>(tap.refused()), tap.matched());
    total += tap.written();
  };
  for (int a = 0; a < agents; ++a) {
    const auto i = static_cast<std::size_t>(a);
    line(("observations " + std::to_string(a + 1)).c_str(), *obs[i]);
    line(("codes " + std::to_string(a + 1)).c_str(), *codes[i]);
    line(("deliveries " + std::to_string(a + 1)).c_str(), *delivered[i]);
    line(("actions " + std::to_string(a + 1)).c_str(), *actions[i]);
    line(("codebooks " + std::to_string(a + 1)).c_str(), *codebooks[i]);
    line(("Q-tables " + std::to_string(a + 1)).c_str(), *qtables[i]);
  }
  line("step results", results);
  line("phase controls", controls);
  line("channel settings", settings);
  line("channel stats", stats);
  line("process status", statuses);
  line("phase summaries", summaries);
  line("progress", progress);
  line("results", evaluated);
  std::printf(
      "flood: run %llu, %llu rounds (%llu well-formed, %llu malformed), %llu samples in "
      "%.1f s, %.0f samples/s\n",
      static_cast<unsigned long long>(run), static_cast<unsigned long long>(forged + malformed),
      static_cast<unsigned long long>(forged), static_cast<unsigned long long>(malformed),
      static_cast<unsigned long long>(total), s, static_cast<double>(total) / s);
  return run == 0 ? 1 : 0;
}

}  // namespace saic::test
