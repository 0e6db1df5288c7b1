"""uav_coop: cooperative multi-UAV search and path planning under intermittent
communication. The ROS-free core: every algorithm lives here once (no rclpy import)."""

__version__ = "0.1.0"
