<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for tests: every participant on the loopback interface only, discovery by unicast to 127.0.0.1
     (lo carries no multicast), so that no test traffic leaves the machine. CYCLONEDDS_URI=file://THIS. -->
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
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
