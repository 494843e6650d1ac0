<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only Cyclone DDS configuration for tests and local runs.
     Unicast discovery on lo (lo has no multicast): participants find each
     other through the participant-index port range, widened from Cyclone's
     default of 10 to 120 indices so a domain holds 120 processes.
     Large samples (1 MB weights, trajectory chunks) go in 60 kB fragments
     with generous socket buffers and writer history watermarks, so they do
     not cause retransmit storms. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="false"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>60000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>119</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <LeaseDuration>3s</LeaseDuration>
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
