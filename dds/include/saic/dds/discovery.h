// What is on a domain: the endpoints announced on the built-in discovery topics
// (DCPSPublication, DCPSSubscription), like `ros2 topic list`.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "saic/dds/entity.h"

namespace saic::dds {

struct EndpointInfo {
  bool writer = false;
  std::string topic;
  std::string type;
  std::vector<std::string> partitions;
};

// Listens for `wait` (discovery takes a moment) and returns every endpoint seen, ours included.
std::vector<EndpointInfo> DiscoverEndpoints(const Participant& participant,
                                            std::chrono::milliseconds wait);

}  // namespace saic::dds
