<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: GPL-3.0-or-later -->
<!--
  cyclonedds-local.xml - Cyclone DDS on one machine, over loopback only.

  Works whether or not lo is multicast-capable (the sandbox's lo is not,
  unless `ip link set lo multicast on`): discovery is unicast to 127.0.0.1
  on the ports of participant indexes 0..MaxAutoParticipantIndex, data
  unicast too.  Use with
    CYCLONEDDS_URI=file://$PWD/configs/cyclonedds-local.xml build/tools/hil monitor
  The domain id still separates runs (each domain has its own ports).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
