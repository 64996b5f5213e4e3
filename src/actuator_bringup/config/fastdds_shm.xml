<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for camera frames between processes on one machine.
  The default shared-memory segment (~0.5 MB) is smaller than one 640x480 rgb8
  frame (921,600 bytes), so frames fall back to fragmented UDP: slow with
  reliable QoS and lossy with sensor-data QoS. A 16 MB segment carries them
  whole. UDPv4 stays for peers on other machines.
  Use: export FASTRTPS_DEFAULT_PROFILES_FILE=<this file> before starting nodes.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_16mb</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp_v4</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="actuator_shm_participant" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>shm_16mb</transport_id>
        <transport_id>udp_v4</transport_id>
      </userTransports>
    </rtps>
  </participant>
</profiles>
