<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS for servotune on one machine (DESIGN.md §5): loopback only, no multicast; participants
     find each other by unicast SPDP to 127.0.0.1 (the participant-index ports of the domain).
     Large samples (an HDD request is ~7 MB) go as 65500-byte fragments into an 8 MB socket buffer
     (a 10 MB minimum is refused where net.core.rmem_max is 8 MiB). Used by servotuned and the CLI
     unless CYCLONEDDS_URI or a configured file says otherwise. The domain id comes from the caller. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" multicast="false" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- Unicast discovery: each participant takes the next free index, peers probe indices
           0..MaxAutoParticipantIndex on 127.0.0.1. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="8MB" />
    </Internal>
  </Domain>
</CycloneDDS>
