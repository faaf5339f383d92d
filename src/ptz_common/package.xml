<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_common</name>
  <version>0.1.0</version>
  <description>ROS-free shared core of PTZ-HRL: the PtzCommand mirror and its validation, head limits and state, the head kinematics integrator, calibrated optics, the pinhole camera model, angles, detections and assignments, and the paper's default camera values; ros/ holds the symmetric message converters and the clean-shutdown spin of every node process.</description>
  <maintainer email="dev@ptz-hrl.invalid">PTZ-HRL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <!-- only ptz_common.ros imports these -->
  <exec_depend>ptz_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
