<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile of every WBRD node (the launcher points FASTRTPS_DEFAULT_PROFILES_FILE
  here unless the caller's environment already does). ROS QoS (reliability, durability,
  history) still comes from the topic contract; this sets only what ROS cannot:

  heartbeatPeriod 0.1 s (Fast DDS default 3 s): a reliable writer's periodic heartbeat is
  what makes a reader acknowledge, or ask again for, a sample it missed. With 3 s a sample
  lost while endpoints match, or the last `mode` of a walk, waits up to 3 s to be repaired
  or acknowledged; the controller waits for those acknowledgements before it exits.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="wbrd_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="wbrd_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
