# The distributed deployment of the default mission (ingress then search): one container per
# node on one ROS domain, like separate hosts.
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
    command: ["ros2_ws/start_world.sh", "--scenario", "ingress", "--out", "/uav_coop/out/compose"]
    volumes: ["../out:/uav_coop/out"]
  ground:
    <<: *node
    command: ["ros2_ws/start_ground.sh", "--scenario", "ingress"]
  uav0:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "0", "--scenario", "ingress"]
  uav1:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "1", "--scenario", "ingress"]
  uav2:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "2", "--scenario", "ingress"]
  uav3:
    <<: *node
    command: ["ros2_ws/start_uav.sh", "3", "--scenario", "ingress"]

networks:
  uav_net: {}
