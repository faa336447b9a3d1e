<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for mvbayes_ros part fields (0.5 MB per camera-frame as uint8 at stride 8).
     The default shared-memory segment (0.5 MB) cannot hold one such message, so they would go
     over fragmented UDP, where a lost fragment stalls a reliable reader for seconds. A 32 MB
     segment keeps a frame's cameras in shared memory on one host; UDP stays for discovery and
     other hosts. Use: export FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (and
     FASTDDS_DEFAULT_PROFILES_FILE for newer Fast DDS) for every process of the pipeline. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_large</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
      <maxMessageSize>4194304</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="mvbayes_large_data" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm_large</transport_id>
        <transport_id>udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
