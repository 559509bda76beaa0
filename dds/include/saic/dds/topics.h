// The project's topics: for each topic type its name, QoS recipe and partition rule, in one
// place (dds/README.md has the same table with writers and readers).
//
// Per-agent topics travel in the partition AgentPartition(id) = "agent<id>" of the agent that
// writes or reads them: what agent i writes and reads is kept apart by partition (DDS Security
// grants permissions per topic and partition), not only by the agent_id key. The others use the
// default partition. MakeTopic<T>(participant) creates a topic with its name and recipe.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "saic/dds/entity.h"
#include "saic/dds/qos.h"
#include "saic/dds/topic.h"
#include "saic/dds/types.h"

namespace saic::dds {

// The partition of agent `agent_id` (1-based): "agent1", "agent2", ...
inline std::string AgentPartition(int agent_id) {
  if (agent_id < 1)
    throw std::invalid_argument("agent id must be >= 1, got " + std::to_string(agent_id));
  return "agent" + std::to_string(agent_id);
}

template <class T>
struct TopicSpec;

#define SAIC_DDS_TOPIC_SPEC(type, topic_name, per_agent, recipe) \
  template <>                                                    \
  struct TopicSpec<type> {                                       \
    static constexpr std::string_view kName = topic_name;        \
    static constexpr bool kPerAgent = per_agent;                 \
    static Qos qos() { return recipe; }                          \
  }

// clang-format off
//                  type                   name                     per agent  recipe
SAIC_DDS_TOPIC_SPEC(msg::ObservationBatch, "saic_observation",      true,  Qos::StepTraffic());
SAIC_DDS_TOPIC_SPEC(msg::CodeBatch,        "saic_code",             true,  Qos::StepTraffic());
SAIC_DDS_TOPIC_SPEC(msg::DeliveredBatch,   "saic_delivered",        true,  Qos::StepTraffic());
SAIC_DDS_TOPIC_SPEC(msg::ActionBatch,      "saic_action",           true,  Qos::StepTraffic());
SAIC_DDS_TOPIC_SPEC(msg::StepResultBatch,  "saic_step_result",      false, Qos::StepTraffic());
SAIC_DDS_TOPIC_SPEC(msg::PhaseControl,     "saic_phase_control",    false, Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::Codebook,         "saic_codebook",         true,  Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::ChannelSettings,  "saic_channel_settings", false, Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::ChannelStats,     "saic_channel_stats",    false, Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::ProcessStatus,    "saic_process_status",   false, Qos::Status());
SAIC_DDS_TOPIC_SPEC(msg::PhaseSummary,     "saic_phase_summary",    false, Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::QTable,           "saic_qtable",           true,  Qos::LateJoiner());
SAIC_DDS_TOPIC_SPEC(msg::Progress,         "saic_progress",         false, Qos::Monitor());
SAIC_DDS_TOPIC_SPEC(msg::Result,           "saic_result",           false, Qos::LateJoiner());
// clang-format on

#undef SAIC_DDS_TOPIC_SPEC

template <class T>
concept ProjectTopic = requires {
  TopicSpec<T>::kName;
};

// The project's topic of type T, with its name and QoS recipe.
template <ProjectTopic T>
Topic<T> MakeTopic(const Participant& participant) {
  return Topic<T>(participant, std::string(TopicSpec<T>::kName), TopicSpec<T>::qos());
}

}  // namespace saic::dds
