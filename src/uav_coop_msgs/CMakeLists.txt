cmake_minimum_required(VERSION 3.8)
project(uav_coop_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Observation.msg"
  "msg/TeamMessage.msg"
  "msg/GroundReport.msg"
  "msg/RadioDelivery.msg"
  "msg/Command.msg"
  "msg/LinkStats.msg"
  "msg/MissionStatus.msg"
  "msg/TeammateEstimate.msg"
  "msg/ReferencePlan.msg"
  "msg/Threat.msg"
  "msg/TransitReport.msg"
  "msg/ParetoFront.msg"
  "msg/PlanPacket.msg"
  "msg/Heartbeat.msg"
  DEPENDENCIES std_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
