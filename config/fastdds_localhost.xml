<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS participant profile of every node of the suite (scripts/env.sh and the launcher point
     FASTRTPS_DEFAULT_PROFILES_FILE here): localhost means localhost.

     - Transports: shared memory and UDPv4 on the loopback interface only (interfaceWhiteList
       127.0.0.1, Fast DDS 2.14); the builtin transports (UDP on every interface) are off, so no
       socket is bound to a non-loopback address and a participant on eth0 cannot discover the
       suite (tests/hostile/test_localhost_only.py).
     - User data over shared memory: no defaultUnicastLocatorList, so each participant offers
       both transports' default locators and Fast DDS sends to a reader on this host through
       shared memory. Over loopback UDP the bursts of a fast replay overflowed the readers'
       socket buffers: 200,000-500,000 datagrams dropped in one entry at 10 Hz and 100x
       (/proc/net/snmp RcvbufErrors), each resent by the reliable protocol; that entry cost
       3.6-4.7 ms of CPU per state at 42-53x, with shared memory 2.4 ms at 80x (docs/nodes.md).
     - Discovery: initial peers 127.0.0.1 only; a peer without a port is tried on the first
       maxInitialPeersRange participant ids of the domain (default 4 is fewer than the suite's
       player, analyzer, monitor, two recorders, launcher and a tool or two).
     - More, faster initial announcements: without them about 6% of starts on this machine waited
       ~3 s for the periodic one (shared/notes, sec. 6).
     - Reliable writers' periodic heartbeat every 100 ms (Fast DDS default: 3 s). A reader
       acknowledges what it got when a heartbeat asks, so a writer waiting for every reader's
       acknowledgement (the player at the end of the trajectory, every node as it stops) waited
       up to 3 s for the next one; heartbeats are sent only while something is unacknowledged.
     A run across machines uses config/fastdds_network.xml (reentry-advisory launch - -network). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>reentry_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>reentry_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="reentry_default" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>reentry_shm</transport_id>
        <transport_id>reentry_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>200000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
        </discovery_config>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="reentry_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
