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
     MaxMessageSize stays below a common 9000 B jumbo MTU minus headers. -->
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
    </Internal>
  </Domain>
</CycloneDDS>
