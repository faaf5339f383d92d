<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_viz</name>
  <version>0.1.0</version>
  <description>Pictures of the system: a ROS-free core that draws camera mosaics (boxes, ids, confidence, the LEA's target with its offset arrow and an inset) and top-down maps (FOV wedges, targets, assignments) of an episode from the fast simulator or a recorded bag, as PNG and GIF; viz_node (MarkerArray and mosaic Image for RViz); foxglove_server (the same channels over foxglove-sdk's WebSocket, no ROS needed).</description>
  <maintainer email="dev@ptz-hrl.invalid">PTZ-HRL developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ptz_interfaces</exec_depend>
  <exec_depend>ptz_common</exec_depend>
  <!-- the renderer and World re-draw recorded views; ptz_lab's option env plays fast-sim episodes -->
  <exec_depend>ptz_sim_node</exec_depend>
  <exec_depend>ptz_lea_node</exec_depend>
  <exec_depend>ptz_gpa_node</exec_depend>
  <exec_depend>ptz_lab</exec_depend>
  <exec_depend>ptz_bag</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <!-- foxglove-sdk: pip only (scripts/requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
