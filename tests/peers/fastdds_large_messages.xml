<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS (rmw_fastrtps_cpp) with UDP socket buffers large enough for the graph's camera images (0.4 MB) and
     LiDAR clouds (several MB), which arrive as bursts of fragments: with the kernel's default receive buffer
     (net.core.rmem_default, ~200 KB) a ROS 2 subscriber drops most images and every cloud. Use it with
     FASTRTPS_DEFAULT_PROFILES_FILE=<this file>; the kernel caps the size at net.core.rmem_max (cargo xtask
     setup raises it to 64 MiB). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_large_buffers</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>33554432</sendBufferSize>
      <receiveBufferSize>33554432</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="large_messages" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>udp_large_buffers</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
