<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS 0.10.2 configuration of the saic containers (docker/compose.yaml): every process
  runs in its own container on the compose project's private network (internal: no route out),
  and talks only to the other services of that network, by unicast.
  - AllowMulticast false: no multicast at all (the workplace's network rule). The processes add
    a guard fragment that sets it false again (dds/README.md), whatever this file says.
  - Interface: chosen by Cyclone (autodetermine), i.e. the container's one non-loopback
    interface. Not named "eth0" on purpose: `docker network disconnect` + `connect` gives the
    container the same address on an interface with another name (eth1), see
    tests/docker/docker_test.sh disconnect.
  - Peers by service name (Docker's DNS on the project network). A name resolves only while its
    container runs, so the image's entrypoint (docker/saic-entry.sh) waits until every peer in
    SAIC_PEERS resolves before it starts the process. saic-ctl's container (docker compose run
    ctl ...) is not a peer: it names the others, and they learn its address from its
    participant announcement.
  - ParticipantIndex auto: unicast discovery probes indices 0..MaxAutoParticipantIndex on every
    peer; one process per container needs index 0 only, 3 leaves room for a process with a few
    participants and keeps the probing small.
  - Ports: 7400 + 250 * domain (+10 + 2 * index), inside the private network only.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>3</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="environment"/>
        <Peer address="channel"/>
        <Peer address="agent-1"/>
        <Peer address="agent-2"/>
        <Peer address="coordinator"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
