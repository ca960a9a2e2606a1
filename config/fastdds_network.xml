<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS participant profile of a network run (reentry-advisory launch - -network): the
     builtin transports (UDPv4 on every interface, multicast discovery, ROS_STATIC_PEERS honoured),
     so nodes on other machines of the domain discover the suite and read its topics. Only for a
     network you trust: DDS has no authentication here. The default is config/fastdds_localhost.xml.
     More, faster initial announcements: without them about 6% of starts on this machine waited
     ~3 s for the periodic one (shared/notes, sec. 6). Reliable writers' heartbeat every 100 ms as in
     config/fastdds_localhost.xml (there: why). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="reentry_default" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>200000000</nanosec></period>
          </initialAnnouncements>
          <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="reentry_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
