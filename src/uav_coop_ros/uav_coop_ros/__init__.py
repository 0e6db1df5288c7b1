"""What the uav_coop nodes share (:mod:`uav_coop_ros.node_tools`)."""
