<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_coop_ros</name>
  <version>0.1.0</version>
  <description>What the uav_coop nodes share: QoS profiles from the protocol's named specs, simulated time stamps, quiet lock-step endpoints and the nodes' main().</description>
  <maintainer email="uav-coop@example.org">uav_coop developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>uav_coop</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>domain_coordinator</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>uav_coop_msgs</exec_depend>
  <exec_depend>python3-foxglove-sdk</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
