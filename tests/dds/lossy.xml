<?xml version="1.0" encoding="UTF-8" ?>
<!--
  launch/dds/loopback.xml with 10 % packet loss: Cyclone drops 100 per mille of the packets
  every process sends (Internal/Test/XmitLossiness, applied before sendmsg, so the loss is on
  loopback with no privileges needed), and repairs sooner than by default: a heartbeat every
  5 ms instead of 100 ms (tests/netns/netns_test.sh has 20 ms), and a NACK 1 ms after a
  heartbeat shows a gap instead of 10 ms. In lockstep every lost sample stalls the step until
  the writer's next heartbeat: 300 episodes (4x4, 4 lanes) took 36.6 s with 20 ms, 7.6 s with
  5 ms. Used by tests/dds/loss_test.sh; by hand, give
  this file to launch/run-local.sh as its DDS configuration (the dds-config option).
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
    <Internal>
      <HeartbeatInterval min="1 ms" minsched="2 ms">5 ms</HeartbeatInterval>
      <NackDelay>1 ms</NackDelay>
      <Test>
        <XmitLossiness>100</XmitLossiness>
      </Test>
    </Internal>
  </Domain>
</CycloneDDS>
