<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile used by every process safedrive starts (FASTRTPS_DEFAULT_PROFILES_FILE).
  - Shared memory with a 16 MiB segment: a 1242x375 rgb8 image is 1.4 MB, more than the
    default 512 KiB segment, and frames would otherwise be lost.
  - DDS never sends a packet off this machine, and no socket is bound to another address:
    one UDPv4 transport restricted to 127.0.0.1 (no builtin transports), discovery by
    unicast to the 127.0.0.1 peers only (no multicast locator), user and discovery
    traffic received on 127.0.0.1 only. The user-traffic locators are left to Fast DDS
    (shared memory first, UDP on the allowed 127.0.0.1): listing a UDP locator there
    would take the images off shared memory.
  - safedrive_common.env runs this profile with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
    (the profile does what LOCALHOST means). With LOCALHOST, rmw_fastrtps 8.4 adds a second
    UDPv4 transport without any interface restriction, whose send sockets bind 0.0.0.0 and
    the machine's external address.
  - maxInitialPeersRange 32: announcements go to the ports of participant ids 0-31 on
    127.0.0.1, so up to 32 ROS processes on this host find each other (as rmw's LOCALHOST).
  test/test_network_loopback.py reads every socket of the graph's processes and fails on
  any address that is not 127.0.0.1.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>safedrive_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>safedrive_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="safedrive_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>safedrive_shm</transport_id>
        <transport_id>safedrive_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <!-- A unicast list and no multicast list: no multicast socket is opened. -->
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
