<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS participant profile used by every node of the suite (scripts/env.sh points
     FASTRTPS_DEFAULT_PROFILES_FILE here). More, faster initial announcements: without them about
     6% of starts on this machine waited ~3 s for the periodic one (shared/notes, sec. 6). -->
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
</profiles>
