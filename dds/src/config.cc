#include "saic/dds/config.h"

#include <cstdlib>

namespace saic::dds {

bool UsesEnvironmentConfig() {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return uri != nullptr && uri[0] != '\0';
}

std::string EffectiveConfig(std::string_view extra) {
  std::string config(kProjectDefaults);
  config += ",";
  if (UsesEnvironmentConfig())
    config += std::getenv("CYCLONEDDS_URI");
  else
    config += LoopbackConfig();
  // Cyclone reads a comma-separated list of files and XML fragments.
  if (!extra.empty()) {
    config += ",";
    config += extra;
  }
  config += ",";
  config += kMulticastGuard;
  return config;
}

}  // namespace saic::dds
