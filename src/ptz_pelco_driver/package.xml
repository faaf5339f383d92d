<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_pelco_driver</name>
  <version>0.1.0</version>
  <description>Hardware drivers: Pelco-D codec and serial transport, device emulator, ONVIF PTZ backend, pelco_driver_node and onvif_driver_node.</description>
  <maintainer email="dev@ptz-hrl.invalid">PTZ-HRL developers</maintainer>
  <license>Apache-2.0</license>

  <!-- the shared core: HeadCommand/HeadState, limits, optics, kinematics, angles, defaults,
       and ptz_common.ros's message converters -->
  <exec_depend>ptz_common</exec_depend>
  <!-- only the *_node.py files and ros/ import these -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ptz_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-requests</exec_depend>
  <!-- onvif-zeep (and zeep) come from pip: scripts/requirements.txt pins them -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
