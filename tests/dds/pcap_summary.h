// Reads the packet capture Cyclone DDS writes with <Tracing><PacketCaptureFile> (0.10.2,
// q_pcap.c: classic pcap, native byte order, LINKTYPE_RAW, an IPv4 and UDP header before every
// RTPS message; sent packets carry TTL 255, received ones TTL 128) and counts where they went.
// Used by the multicast-off test; its own unit test feeds it a synthetic multicast packet.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace saic::dds::testing {

struct PcapSummary {
  int packets = 0;
  int sent = 0;              // TTL 255
  int sent_to_loopback = 0;  // sent, destination 127.0.0.0/8
  int multicast = 0;         // any packet whose destination is 224.0.0.0/4
  int to_ports = 0;          // any packet whose destination port is in `ports` (see Summarize)
};

// IPv4 address octets from the 4 bytes of a header field (network order).
inline std::array<std::uint8_t, 4> Octets(const unsigned char* p) {
  return {p[0], p[1], p[2], p[3]};
}

// Counts the packets of `path`; to_ports counts destinations in `ports` (e.g. the multicast ports).
inline PcapSummary Summarize(const std::string& path, const std::vector<int>& ports = {}) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open pcap file " + path);
  unsigned char header[24];
  if (!in.read(reinterpret_cast<char*>(header), sizeof header))
    throw std::runtime_error(path + ": no pcap header");
  std::uint32_t magic, linktype;
  std::memcpy(&magic, header, 4);
  std::memcpy(&linktype, header + 20, 4);
  if (magic != 0xa1b2c3d4u) throw std::runtime_error(path + ": not a native-order pcap file");
  if (linktype != 101) throw std::runtime_error(path + ": link type is not raw IP");
  PcapSummary s;
  unsigned char rec[16];
  while (in.read(reinterpret_cast<char*>(rec), sizeof rec)) {
    std::uint32_t incl;
    std::memcpy(&incl, rec + 8, 4);
    std::vector<unsigned char> pkt(incl);
    if (!in.read(reinterpret_cast<char*>(pkt.data()), static_cast<std::streamsize>(incl)))
      throw std::runtime_error(path + ": truncated packet");
    if (incl < 28 || (pkt[0] >> 4) != 4) continue;  // not IPv4 + UDP
    ++s.packets;
    const auto dst = Octets(&pkt[16]);
    const int ihl = (pkt[0] & 0x0f) * 4;
    const int dport = (pkt[ihl + 2] << 8) | pkt[ihl + 3];
    const bool sent = pkt[8] == 255;
    s.sent += sent;
    if (sent && dst[0] == 127) ++s.sent_to_loopback;
    if (dst[0] >= 224 && dst[0] <= 239) ++s.multicast;
    for (int p : ports) s.to_ports += dport == p;
  }
  return s;
}

}  // namespace saic::dds::testing
