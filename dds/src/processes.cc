#include "saic/dds/processes.h"

#include <stdexcept>

namespace saic::dds {
namespace {

// The table: each role's name, in the order of a run's processes.
struct Row {
  msg::Role role;
  const char* name;
};
// clang-format off
constexpr Row kTable[] = {
    {saic_msg_ROLE_ENVIRONMENT, "environment"},
    {saic_msg_ROLE_CHANNEL,     "channel"},
    {saic_msg_ROLE_AGENT,       "agent"},        // one per agent: "agent<i>"
    {saic_msg_ROLE_COORDINATOR, "coordinator"},
    {saic_msg_ROLE_CTL,         "ctl"},          // not part of a run
};
// clang-format on

}  // namespace

const char* RoleName(int role) {
  for (const Row& r : kTable)
    if (static_cast<int>(r.role) == role) return r.name;
  return "?";
}

const char* StateName(int state) {
  static const char* const names[] = {"starting", "ready", "running", "stopping", "done", "failed"};
  return state >= 0 && state < 6 ? names[state] : "?";
}

ProcessId Process(msg::Role role, int agent_id) {
  const std::string name = RoleName(role);
  if (name == "?") throw std::invalid_argument("role " + std::to_string(role) + " is unknown");
  if (role != saic_msg_ROLE_AGENT) return {name, role, 0};
  if (agent_id < 1)
    throw std::invalid_argument("agent id must be >= 1, got " + std::to_string(agent_id));
  return {name + std::to_string(agent_id), role, agent_id};
}

std::vector<ProcessId> RunProcesses(int agents) {
  std::vector<ProcessId> out;
  for (const Row& r : kTable) {
    if (r.role == saic_msg_ROLE_CTL) continue;
    if (r.role != saic_msg_ROLE_AGENT) {
      out.push_back(Process(r.role));
      continue;
    }
    for (int i = 1; i <= agents; ++i) out.push_back(AgentProcess(i));
  }
  return out;
}

std::vector<std::string> RunNames(int agents) {
  std::vector<std::string> out;
  for (const ProcessId& p : RunProcesses(agents)) out.push_back(p.name);
  return out;
}

std::vector<std::string> PeerNames(int agents) {
  std::vector<std::string> out;
  for (const ProcessId& p : RunProcesses(agents))
    if (p.role != saic_msg_ROLE_COORDINATOR) out.push_back(p.name);
  return out;
}

}  // namespace saic::dds
