// saic-channel: the rate-limited channel between the agents, as a DDS process.
//   saic-channel --config F [--domain D]
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "channel_node.h"

int main(int argc, char** argv) {
  saic::dds::ShutdownSignal::Install();
  CLI::App app{"saic-channel: the rate-limited channel over DDS"};
  saic::dds::ChannelOptions o;
  app.add_option("--config", o.config, "experiment config (the coordinator's)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--checkpoint-dir", o.checkpoint_dir,
                 "folder for checkpoints (its channel/ part), to resume after a restart");
  CLI11_PARSE(app, argc, argv);
  spdlog::flush_on(spdlog::level::info);  // logs are read live (launch scripts, tests)
  spdlog::info("saic-channel: config {}, domain {}", o.config, o.domain);
  try {
    saic::dds::ChannelNode node(o);
    return node.Run();
  } catch (const saic::dds::Interrupted& e) {
    spdlog::warn("saic-channel: {}", e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("saic-channel: {}", e.what());
    return 1;
  }
}
