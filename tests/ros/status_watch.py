"""The mission's /mission_status on a domain, read from the test process (a viewer would)."""

from __future__ import annotations

import rclpy
from rclpy.executors import SingleThreadedExecutor
from waiting import spin_until

from uav_coop import protocol
from uav_coop_msgs.msg import MissionStatus
from uav_coop_ros.node_tools import qos_profile


class StatusWatch:
    """A node on ``domain`` of its own context that keeps the last MissionStatus it heard."""

    def __init__(self, domain: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("test_status_watch", context=self.context)
        self.last: MissionStatus | None = None
        self.node.create_subscription(
            MissionStatus, protocol.MISSION_STATUS_TOPIC, self._on_status, qos_profile(protocol.LATCHED)
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on_status(self, msg: MissionStatus) -> None:
        self.last = msg

    def wait_for_step(self, step: int, timeout: float) -> MissionStatus:
        """The first status of step ``step`` or later; fails the test after ``timeout`` s."""
        spin_until(self.executor, lambda: self.last is not None and self.last.step >= step, timeout, f"step {step}")
        assert self.last is not None
        return self.last

    def close(self) -> None:
        if self.context.ok():
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> StatusWatch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
