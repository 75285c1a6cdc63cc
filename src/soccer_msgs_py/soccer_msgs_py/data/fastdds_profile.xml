<?xml version="1.0" encoding="UTF-8" ?>
<!-- Default Fast DDS profile of every soccer node: a shared-memory segment large enough for a
     1280x960 rgb8 image (the default 512 KB is smaller than 640x480 and such images went as
     UDP fragments that best-effort readers lost), and UDPv4 for discovery and other hosts. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>soccer_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
      <maxMessageSize>4194304</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>soccer_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="soccer_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>soccer_shm</transport_id>
        <transport_id>soccer_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
