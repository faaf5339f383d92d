<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ptz_lab</name>
  <version>0.1.0</version>
  <description>ROS-free research lab: Gymnasium and option-level envs, the LEA-on-World scheduler, LEA and GPA trainers, MADDPG, baselines, oracle, metrics, evaluate and eval_lea. Imports the runtime packages' cores directly and never goes through DDS.</description>
  <maintainer email="dev@ptz-hrl.invalid">PTZ-HRL developers</maintainer>
  <license>Apache-2.0</license>

  <!-- the cores it runs together; no rclpy and no message package -->
  <exec_depend>ptz_common</exec_depend>
  <exec_depend>ptz_sim_node</exec_depend>
  <exec_depend>ptz_lea_node</exec_depend>
  <exec_depend>ptz_gpa_node</exec_depend>
  <exec_depend>ptz_bag</exec_depend>  <!-- stream_record.episode_from_bag reads bags -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- gymnasium, motmetrics: pip only (scripts/requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
