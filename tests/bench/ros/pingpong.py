"""Echo side of the rclpy loopback round-trip measurement: republishes /bench/ping on
/bench/pong with the lock-step QoS, until killed."""

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from uav_coop import protocol
from uav_coop_msgs.msg import TeamMessage
from uav_coop_ros.node_tools import JoinWhenHeard, qos_profile


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("bench_echo")
    qos = qos_profile(protocol.LOCKSTEP)
    pub = node.create_publisher(TeamMessage, "/bench/pong", qos)

    # VOLATILE, as the lock-step: subscribe once the answer's writer is heard
    def subscribe() -> None:
        node.create_subscription(TeamMessage, "/bench/ping", pub.publish, qos)

    join = JoinWhenHeard(node, [pub], subscribe, reader="bench_ping")  # noqa: F841 (its timer must live)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
