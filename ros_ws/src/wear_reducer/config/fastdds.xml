<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the twin (scripts/ros-env.sh exports FASTRTPS_DEFAULT_PROFILES_FILE).
     sim_node keeps up to max_in_flight chunks (several MB) unacknowledged per reader; in the
     default 512 kB shared-memory segment the writer then recycles buffers that a slower
     reader has not read yet, and the reliable protocol repairs them only at the next
     heartbeat (3 s by default): measured, 3-s stalls of the twin.  A 64 MB segment holds the
     whole window; a 50 ms heartbeat bounds any repair that is still needed. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>twin_shm</transport_id>
        <type>SHM</type>
        <segment_size>67108864</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>twin_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="wear_reducer_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>twin_shm</transport_id>
          <transport_id>twin_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="wear_reducer_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
