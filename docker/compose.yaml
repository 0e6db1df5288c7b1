# The distributed deployment: one container per node on one ROS domain, like separate hosts.
#   docker compose -f docker/compose.yaml up --build
# results.json lands in ./out/compose (the world's --out). Images are not built by CI.
x-node: &node
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: uav_coop
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
  networks: [uav_net]

services:
  world:
    <<: *node
    command: ["ros2_ws/start_world.sh", "--scenario", "default", "--out", "/uav_coop/out/compose"]
    volumes: ["../out:/uav_coop/out"]
  uav0:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "0", "--scenario", "default"]
  uav1:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "1", "--scenario", "default"]
  uav2:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "2", "--scenario", "default"]
  uav3:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "3", "--scenario", "default"]

networks:
  uav_net: {}
