// Which Cyclone DDS configuration the project's participants use (the network rule: traffic only
// to loopback, never to Cyclone's default multicast group the default SPDP multicast group).
//
// A Participant creates its domain explicitly with dds_create_domain(domain, EffectiveConfig()):
//   0. first, kProjectDefaults: sizing that any later source may override;
//   1. base: $CYCLONEDDS_URI when it is set and not empty (a user's own choice, e.g. a network
//      namespace config from launch/dds/); otherwise the project's loopback configuration,
//      launch/dds/loopback.xml, embedded in the library when it is built (so a binary behaves
//      the same from any working directory and never falls back to Cyclone's defaults);
//   2. then the caller's extra XML fragments (tests: tracing, packet capture, loss injection);
//   3. last, kMulticastGuard, which forces AllowMulticast=false whatever came before.
// Cyclone merges the sources in this order, later ones winning (ddsi_config_init). Note that a
// <Domain Id="n"> element whose n differs from the participant's domain is skipped silently,
// which is why the project's files say Id="any".
#pragma once

#include <string>
#include <string_view>

namespace saic::dds {

// The text of launch/dds/loopback.xml as it was when the library was built.
std::string_view LoopbackConfig();
// Where that file is in the source tree the library was built from (for messages and docs).
std::string_view LoopbackConfigPath();

// Put first in every configuration, so that every file (loopback, Docker, network namespaces,
// DDS Security, a user's own) gets it and may override it. Cyclone's receive buffers at 256 KiB
// instead of its default 1 MiB: a receive thread carves each incoming message out of its
// current buffer and takes the space back at once unless the message must be kept for a while
// (discovery data on its way to the delivery queue, a sample out of order); the kept ones creep
// through the buffer, about 1.5 KB/s here, and the buffer is freed only when it is full. With
// 1 MiB that made every process's RSS climb about 1 MB over 10-12 minutes and fall back (the soak,
// docs/soak.md); with 256 KiB the saw is a quarter as tall. Large samples are unaffected (their
// fragments may span buffers).
inline constexpr std::string_view kProjectDefaults =
    "<CycloneDDS><Domain Id=\"any\"><Sizing><ReceiveBufferSize>256KiB</ReceiveBufferSize>"
    "</Sizing></Domain></CycloneDDS>";

// Appended last to every configuration: multicast stays off, whatever CYCLONEDDS_URI says.
inline constexpr std::string_view kMulticastGuard =
    "<CycloneDDS><Domain Id=\"any\"><General><AllowMulticast>false</AllowMulticast>"
    "</General></Domain></CycloneDDS>";

// The configuration string a Participant passes to dds_create_domain (see the top of the file).
std::string EffectiveConfig(std::string_view extra = {});

// Whether EffectiveConfig() starts from $CYCLONEDDS_URI (true) or the embedded file (false).
bool UsesEnvironmentConfig();

}  // namespace saic::dds
