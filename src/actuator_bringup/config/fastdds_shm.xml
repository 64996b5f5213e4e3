<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile for camera frames between processes on one machine.
  The default shared-memory segment (~0.5 MB) is smaller than one 640x480 rgb8
  frame (921,600 bytes), so frames fall back to fragmented UDP: slow with
  reliable QoS and lossy with sensor-data QoS. A 16 MB segment carries them
  whole. UDPv4 stays for peers on other machines.
  Between machines a frame is ~15 UDP datagrams of 64 KB, each ~45 IP fragments
  at MTU 1500. The Linux default socket receive buffer (212,992 bytes) holds less
  than one frame, so a burst overflows it and the kernel drops datagrams (counted
  in Udp:RcvbufErrors of /proc/net/snmp); with a best-effort subscriber (the
  estimator, REP 2003) every frame that loses one datagram is lost: 5-7 of 10
  frames/s arrived. A 4 MiB buffer holds several frames. The kernel caps it at
  net.core.rmem_max (sysctl -w net.core.rmem_max=4194304 on each machine;
  docs/experiments.md, "Across machines").
  A reliable writer's heartbeat (Fast DDS default: every 3 s) is what a reliable
  reader acknowledges. A stopping node waits for those acknowledgements (at most
  0.8 s, actuator_ros_utils.stop_signals.linger) so that its last value (the
  controller's 0 Pa) reaches every reliable reader before the node goes; with the
  default period 10 of 20 waits ran out at 2 s and the others took 0.67-0.99 s,
  with 50 ms every one took 36-57 ms (docs/safety.md, "The linger's acknowledgement").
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
      <receiveBufferSize>4194304</receiveBufferSize>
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
  <data_writer profile_name="actuator_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
