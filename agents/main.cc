// saic-agent --id I: one agent as a DDS process.
//   saic-agent --id I --config F --out DIR [--domain D] [--timeout-s 30] [--checkpoint-dir DIR]
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "agent_node.h"

int main(int argc, char** argv) {
  saic::dds::ShutdownSignal::Install();
  CLI::App app{"saic-agent: one agent over DDS"};
  saic::dds::AgentOptions o;
  int timeout_s = 30;
  app.add_option("--id", o.id, "agent id (1-based)")
      ->required()
      ->check(CLI::Range(1, saic::kNumAgents));
  app.add_option("--config", o.config, "experiment config (the coordinator's)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", o.out, "folder for the agent's Q-table files")->required();
  app.add_option("--checkpoint-dir", o.checkpoint_dir,
                 "folder for checkpoints (its agent<i>/ part), to resume after a restart");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--timeout-s", timeout_s, "give up when a peer is silent this long")
      ->check(CLI::Range(1, 86400));
  CLI11_PARSE(app, argc, argv);
  spdlog::flush_on(spdlog::level::info);  // logs are read live (launch scripts, tests)
  o.timeout = std::chrono::seconds(timeout_s);
  spdlog::info("saic-agent {}: config {}, domain {}", o.id, o.config, o.domain);
  try {
    saic::dds::AgentNode node(o);
    return node.Run();
  } catch (const saic::dds::Interrupted& e) {
    spdlog::warn("saic-agent {}: {}", o.id, e.what());
    return 130;
  } catch (const std::exception& e) {
    spdlog::error("saic-agent {}: {}", o.id, e.what());
    return 1;
  }
}
