<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS transports for a graph on one machine, with shared memory big enough for camera images:
      FASTRTPS_DEFAULT_PROFILES_FILE=scripts/fastdds_shm_localhost.xml python scripts/bench_graph.py ...
  (the fastdds-profile option of scripts/bench_graph.py sets it for itself and every node it starts).

  Why: Fast DDS's default shared-memory segment is 512 KiB per participant. A 640x360 rgb8 image
  (675 KiB) travels as ~11 fragments; with three cameras at 10 Hz the simulator's segment runs
  full, fragments are dropped, best-effort readers lose the samples and reliable ones wait for a
  repair. Measured with scripts/bench_graph.py (3 cameras, 2 repeats, load ~2): image ->
  detections 16-25 ms median and 1-4 % of the frames dropped with the defaults; 3.3 ms and no
  frame dropped with this profile, in the bare pass-through graph as in ours.

  The workspace default for LOCALHOST discovery: scripts/env.sh sets it when the discovery range
  is LOCALHOST and no profile file is set. Its UDP transport is limited to 127.0.0.1, which suits
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST only (a SUBNET graph across hosts or network namespaces
  must not use it, and env.sh does not set it then).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_8mib</transport_id>
      <type>SHM</type>
      <segment_size>8388608</segment_size>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp_localhost</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ptz_shm_localhost" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm_8mib</transport_id>
        <transport_id>udp_localhost</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
