// The processes of a saic run, in one table (protocol layer): the name each one reports on
// saic_process_status (also its checkpoint folder, its log and its DDS Security identity), its
// role and its agent id. Agents are named from their id: agent 1 is "agent1".
//
//   name          role              agent id
//   environment   ROLE_ENVIRONMENT  0
//   channel       ROLE_CHANNEL      0
//   agent<i>      ROLE_AGENT        i = 1..K (the team's size, 2..kMaxAgents)
//   coordinator   ROLE_COORDINATOR  0
//   (ctl          ROLE_CTL          0: saic-ctl, the operator's tool, not part of a run)
//
// launch/run-local.sh, the tests' scripts and docker/compose.yaml spell the same names.
#pragma once

#include <string>
#include <vector>

#include "saic/dds/types.h"
#include "saic/environment.h"

namespace saic::dds {

struct ProcessId {
  std::string name;
  msg::Role role = saic_msg_ROLE_ENVIRONMENT;
  int agent_id = 0;  // 1-based for ROLE_AGENT, else 0
};

// "environment", "agent", "channel", "coordinator", "ctl"; "?" for a value outside the enum.
const char* RoleName(int role);
// "starting", "ready", "running", "stopping", "done", "failed" (ProcessState); "?" else.
const char* StateName(int state);
// The process of `role`; for ROLE_AGENT, agent `agent_id` (1-based, else std::invalid_argument).
ProcessId Process(msg::Role role, int agent_id = 0);
inline ProcessId AgentProcess(int agent_id) { return Process(saic_msg_ROLE_AGENT, agent_id); }
// Every process of a run, in the table's order (saic-ctl status lists them so).
std::vector<ProcessId> RunProcesses(int agents = kNumAgents);
// The names of every process of a run (the start handshake's, saic/dds/pin.h's Roster).
std::vector<std::string> RunNames(int agents = kNumAgents);
// The names of the processes the coordinator runs an experiment with: every one but itself.
std::vector<std::string> PeerNames(int agents = kNumAgents);

}  // namespace saic::dds
