<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS participant profile of every uav_coop process (ros2_ws/env.sh points
  FASTRTPS_DEFAULT_PROFILES_FILE here unless it is set already). Only discovery timing
  differs from Fast DDS's defaults; rmw_fastrtps still applies ROS_AUTOMATIC_DISCOVERY_RANGE
  and ROS_STATIC_PEERS on top of it.

  Why: a mission starts its processes together on few cores, and a participant that missed
  the others' first announcements met them only at the next periodic one, 3 s later by
  default: a 4-UAV mission waited 2.4-3 s between its nodes being ready and its first step
  (tests/bench/results/distribution.md). Announcing every second (and ten times at start)
  costs a few hundred bytes per participant and second on loopback.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="uav_coop_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>10</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
