<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: GPL-3.0-or-later -->
<!--
  cyclonedds-lab.xml - Cyclone DDS on a lab network: several benches and
  monitoring hosts on one LAN.  Separate benches by domain id (hil monitor
  domain option) or by partition (see hil/dds/README.md).
  Name the lab interface instead of letting Cyclone choose:
    <NetworkInterface name="eth1"/>
  Where switches drop multicast, set AllowMulticast to false and list every
  bench and monitoring host as a Peer.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>63</MaxAutoParticipantIndex>
      <!-- <Peers><Peer address="192.168.10.21"/><Peer address="192.168.10.22"/></Peers> -->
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
