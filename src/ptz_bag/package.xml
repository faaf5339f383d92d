<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_bag</name>
  <version>0.1.0</version>
  <description>MCAP rosbag2 recorder and player built on rosbags (no rosbag2 on the wheels): a ROS-free core (typestore with ptz_interfaces, bag writer and reader, QoS rules, playback timing) and the record and play executables.</description>
  <maintainer email="dev@ptz-hrl.invalid">PTZ-HRL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- the typestore reads the installed .msg files; record and play import the classes -->
  <exec_depend>ptz_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>diagnostic_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
