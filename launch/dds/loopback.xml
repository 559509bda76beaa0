<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The project's Cyclone DDS configuration: loopback only (the workplace's network rule).
  Every saic process uses it by default (embedded in libsaic_dds at build time, see
  dds/README.md); shells get it with `source launch/dds/env.sh` (for ddsperf and other tools).
  - lo only, no multicast: Cyclone's default would multicast to the default SPDP multicast group.
  - Unicast discovery needs ParticipantIndex=auto; it probes the indices 0..MaxAutoParticipantIndex
    on the peer, so at most 33 participants per domain on this host.
  - Ports: 7400 + 250 * domain (+10 + 2 * index for the unicast ones): parallel runs use distinct
    domain ids.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
