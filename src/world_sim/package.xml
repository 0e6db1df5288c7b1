<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>world_sim</name>
  <version>0.1.0</version>
  <description>The uav_coop world node: truth, kinematics, sensing, lock-step time and the lossy radio relay.</description>
  <maintainer email="uav-coop@example.org">uav_coop developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>uav_coop_msgs</exec_depend>
  <exec_depend>uav_coop</exec_depend>
  <exec_depend>uav_coop_ros</exec_depend>
  <exec_depend>uav_agent</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ground_planner</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
