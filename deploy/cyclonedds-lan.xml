<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS configuration for containers and LANs.
     Interfaces are chosen automatically; discovery uses multicast where
     the network has it, and unicast to up to three peers named by the
     environment variables GAMATR_DDS_PEER0..2 (host names or addresses,
     e.g. compose service names; Cyclone expands ${VAR:-default} in its
     configuration) on the participant-index ports. GAMATR_DDS_MULTICAST
     (default, true, false, spdp) sets AllowMulticast; false leaves
     discovery to the peers alone.
     Fragment and buffer sizes as in the loopback config, for 1 MB samples;
     MaxMessageSize stays below a common 9000 B jumbo MTU minus headers.
     Retransmission timing for lossy links: a lockstep step waits for
     every broadcast, and a lost packet is repaired only after the
     writer's next heartbeat and the reader's NACK delay (100 ms and
     100 ms by default). Heartbeats every 10 ms (1 ms at the earliest) and
     a 1 ms NACK delay keep 5 % loss on a worker's link to about 0.6 x the
     unimpaired samples/s, against 0.15 x with the defaults
     (docs/benchmarks.md, "Impaired network"). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>${GAMATR_DDS_MULTICAST:-default}</AllowMulticast>
      <MaxMessageSize>8900B</MaxMessageSize>
      <FragmentSize>8800B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${GAMATR_DDS_PEER0:-localhost}"/>
        <Peer address="${GAMATR_DDS_PEER1:-localhost}"/>
        <Peer address="${GAMATR_DDS_PEER2:-localhost}"/>
      </Peers>
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default" max="16MB"/>
      <SocketSendBufferSize min="default" max="4MB"/>
      <Watermarks>
        <WhcHigh>8MB</WhcHigh>
      </Watermarks>
      <HeartbeatInterval min="1ms" minsched="2ms" max="100ms">10ms</HeartbeatInterval>
      <NackDelay>1ms</NackDelay>
    </Internal>
  </Domain>
</CycloneDDS>
