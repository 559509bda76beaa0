// saic-web's DDS side: a participant on the run's domain (the project's loopback configuration,
// as every saic process) that reads what the live view shows and writes channel settings.
//   reads   saic_process_status (with its liveliness), saic_progress (Monitor: best effort,
//           never slows the run), saic_result, saic_channel_stats, saic_codebook (both agent
//           partitions), each sample checked by its validator (saic/dds/validate.h) and
//           dropped and counted when it fails;
//   writes  saic_channel_settings, one request at a time (SetChannel), acknowledged by its
//           request id (ChannelSettings.request_id, echoed in ChannelStats.settings_request_id).
// No per-step topic is read: without multicast every reader costs its writer a packet per
// sample.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "json.h"
#include "saic/dds/dds.h"
#include "saic/dds/node.h"
#include "view.h"

namespace saic::web {

// The answer to POST /api/channel: an HTTP status and its JSON body.
struct SetOutcome {
  int status = 200;
  std::string body;
};

class WebNode {
 public:
  WebNode(int domain, View& view);
  // Reads until `stop` (or SIGINT/SIGTERM, then Interrupted), feeding the view.
  void Run(const std::atomic<bool>& stop);
  // What `saic-ctl channel set` does: the next version of the settings the channel reports,
  // written and acknowledged by the channel within `wait` (200: applied from a step; 409:
  // another setter's request took that version, this one was dropped; 503: no channel
  // answers, or it did not apply them in time). Thread-safe; requests go one at a time.
  SetOutcome SetChannel(const ChannelRequest& request,
                        std::chrono::milliseconds wait = std::chrono::milliseconds(2000));

 private:
  void Keep(const saic::dds::Verdict& v, std::string_view what, bool& ok);
  void TakeStatus();
  int domain_;
  View& view_;
  saic::dds::Participant participant_;
  saic::dds::DropLog drops_;
  saic::dds::Topic<msg::ProcessStatus> status_topic_;
  saic::dds::Topic<msg::Progress> progress_topic_;
  saic::dds::Topic<msg::Result> result_topic_;
  saic::dds::Topic<msg::ChannelStats> stats_topic_;
  saic::dds::Topic<msg::Codebook> codebook_topic_;
  saic::dds::Topic<msg::ChannelSettings> settings_topic_;
  saic::dds::Subscriber agents_;  // the agent partitions (codebooks)
  saic::dds::Reader<msg::ProcessStatus> status_;
  saic::dds::Reader<msg::Progress> progress_;
  saic::dds::Reader<msg::Result> results_;
  saic::dds::Reader<msg::ChannelStats> stats_;
  saic::dds::Reader<msg::Codebook> codebooks_;
  std::timed_mutex set_mutex_;  // one channel request at a time
};

}  // namespace saic::web
